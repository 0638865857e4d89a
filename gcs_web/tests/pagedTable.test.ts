// @vitest-environment happy-dom
import { describe, expect, it } from "vitest";
import { h } from "../src/ui/dom";
import { PagedTable } from "../src/ui/pagedTable";

interface Item {
  name: string;
}

/** A table whose fetches wait until the test answers them, in any order. */
function table() {
  const pending: { q: string; answer: (items: Item[]) => void; fail: (e: Error) => void }[] = [];
  let q = "";
  const t = new PagedTable<Item>({
    label: "Things",
    columns: ["Name"],
    empty: "no things",
    previous: "‹",
    next: "›",
    fetch: (_limit, _offset) =>
      new Promise((resolve, reject) => {
        pending.push({ q, answer: (items) => resolve({ items, total: items.length }), fail: reject });
      }),
    row: (item) => h("tr", {}, h("td", {}, item.name)),
  });
  const names = () => [...t.table.querySelectorAll("tbody td")].map((td) => td.textContent);
  return { t, pending, names, search: (text: string) => (q = text) };
}

const tick = () => new Promise((r) => setTimeout(r, 0));

describe("paged table", () => {
  it("is busy from a request until its answer has drawn", async () => {
    const { t, pending, names } = table();
    const done = t.load();
    expect(t.table.getAttribute("aria-busy")).toBe("true");
    pending[0].answer([{ name: "a" }]);
    await done;
    expect(names()).toEqual(["a"]);
    expect(t.table.hasAttribute("aria-busy")).toBe(false);
  });

  it("stays busy while a newer request is out, and draws only the newest", async () => {
    const { t, pending, names, search } = table();
    search("old");
    const first = t.load();
    search("new");
    const second = t.reset();
    pending[0].answer([{ name: "stale" }]);
    await first;
    await tick();
    expect(names()).toEqual([]);
    expect(t.table.getAttribute("aria-busy")).toBe("true");
    pending[1].answer([{ name: "fresh" }]);
    await second;
    expect(names()).toEqual(["fresh"]);
    expect(t.table.hasAttribute("aria-busy")).toBe(false);
  });

  it("a failed request shows its message and is no longer busy", async () => {
    const { t, pending, names } = table();
    const done = t.load();
    pending[0].fail(new Error("GCS unreachable"));
    await done;
    expect(names()).toEqual(["GCS unreachable"]);
    expect(t.table.hasAttribute("aria-busy")).toBe(false);
  });
});
