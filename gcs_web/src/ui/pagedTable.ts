/**
 * A table of one page of a list endpoint, with the range shown and previous/next
 * buttons. Filters change faster than answers come: only the latest request may draw.
 */

import { h, setChildren, setText } from "./dom";

export const PAGE_SIZE = 50;

interface PageOf<T> {
  items: T[];
  total: number;
}

export interface PagedTableOptions<T> {
  label: string;
  columns: string[];
  /** What the range reads when nothing matches, e.g. "no parcels". */
  empty: string;
  previous: string;
  next: string;
  fetch: (limit: number, offset: number) => Promise<PageOf<T>>;
  row: (item: T) => HTMLElement;
}

export class PagedTable<T> {
  readonly table: HTMLTableElement;
  /** The range and the paging buttons, for the screen's toolbar. */
  readonly controls: HTMLElement[];
  private readonly rows = h("tbody", {});
  private readonly count = h("span", { class: "muted", role: "status" });
  private offset = 0;
  private seq = 0;

  constructor(private readonly o: PagedTableOptions<T>) {
    this.table = h(
      "table",
      { class: "list", "aria-label": o.label },
      h("thead", {}, h("tr", {}, ...o.columns.map((c) => h("th", {}, c)))),
      this.rows,
    );
    this.controls = [
      this.count,
      h("button", { type: "button", class: "btn", onclick: () => this.page(-1) }, o.previous),
      h("button", { type: "button", class: "btn", onclick: () => this.page(1) }, o.next),
    ];
  }

  /** Load from the first page (after a filter changed). */
  reset(): Promise<void> {
    this.offset = 0;
    return this.load();
  }

  async load(): Promise<void> {
    const seq = ++this.seq;
    // Busy until the latest request has drawn: the rows on show are about to be replaced.
    this.table.setAttribute("aria-busy", "true");
    try {
      const page = await this.o.fetch(PAGE_SIZE, this.offset);
      if (seq !== this.seq) return;
      if (page.items.length === 0 && this.offset > 0 && page.total > 0) {
        // The last page emptied meanwhile (a cancel, another operator): step back.
        this.offset = Math.max(0, this.offset - PAGE_SIZE);
        return this.load();
      }
      const range = `${this.offset + 1}–${this.offset + page.items.length} of ${page.total}`;
      setText(this.count, page.total ? range : this.o.empty);
      setChildren(this.rows, ...page.items.map((item) => this.o.row(item)));
    } catch (err) {
      if (seq !== this.seq) return;
      const message = err instanceof Error ? err.message : String(err);
      setChildren(this.rows, h("tr", {}, h("td", { colspan: this.o.columns.length, class: "problem" }, message)));
    } finally {
      // A newer request (a later filter, the step back above) clears it when it has drawn.
      if (seq === this.seq) this.table.removeAttribute("aria-busy");
    }
  }

  private page(dir: number): void {
    this.offset = Math.max(0, this.offset + dir * PAGE_SIZE);
    void this.load();
  }
}
