/** Parcels: register (errors next to their fields), list, search, cancel. */

import { ApiError } from "../api/client";
import { endpoints } from "../api/endpoints";
import type { Parcel } from "../api/types";
import type { AppContext } from "../app";
import { type ParcelStatus, ParcelStatusValues } from "../generated/contracts";
import { fmtDateTime, humanize } from "../lib/format";
import type { Screen } from "../router";
import { confirmDialog } from "../ui/dialog";
import { h, setChildren } from "../ui/dom";
import { FormFields, input } from "../ui/form";
import { PagedTable } from "../ui/pagedTable";

const STATUSES = ["", ...ParcelStatusValues];
const CANCELLABLE: ReadonlySet<ParcelStatus> = new Set(["registered", "assigned"]);

export class ParcelsScreen implements Screen {
  readonly el: HTMLElement;
  private readonly fields = new FormFields();
  private readonly search = input("search", {
    placeholder: "tracking code, name, address",
    "aria-label": "Search parcels",
  });
  private readonly status = h(
    "select",
    { "aria-label": "Filter by status" },
    ...STATUSES.map((s) => h("option", { value: s }, s ? humanize(s) : "Any status")),
  );
  private readonly list: PagedTable<Parcel>;
  private readonly notice = h("div", { role: "status" });
  private debounce: ReturnType<typeof setTimeout> | undefined;

  constructor(private readonly ctx: AppContext) {
    this.list = new PagedTable<Parcel>({
      label: "Parcels",
      columns: ["Tracking", "Recipient", "Address", "Weight", "Status", "Registered", ""],
      empty: "no parcels",
      previous: "‹ Previous",
      next: "Next ›",
      fetch: (limit, offset) =>
        endpoints.parcels(this.ctx.api, { q: this.search.value.trim(), status: this.status.value, limit, offset }),
      row: (p) => this.row(p),
    });
    this.search.addEventListener("input", () => {
      clearTimeout(this.debounce);
      this.debounce = setTimeout(() => void this.list.reset(), 250);
    });
    this.status.addEventListener("change", () => void this.list.reset());
    this.el = h(
      "div",
      { class: "page" },
      h("h2", {}, "Parcels"),
      ctx.canAct ? this.registerCard() : null,
      this.notice,
      h(
        "div",
        { class: "card" },
        h("div", { class: "row" }, this.search, this.status, h("span", { class: "grow" }), ...this.list.controls),
        this.list.table,
      ),
    );
  }

  mounted(): void {
    void this.list.load();
  }

  destroy(): void {
    clearTimeout(this.debounce);
  }

  private registerCard(): HTMLElement {
    const f = this.fields;
    const num = (attrs: Record<string, string | number>) => input("number", { step: "any", ...attrs });
    const submit = h("button", { type: "submit", class: "btn primary" }, "Register parcel");
    const form = h(
      "form",
      { class: "grid", "aria-label": "Register a parcel", novalidate: true },
      f.field("recipient_name", "Recipient name", input("text", { autocomplete: "off" })),
      f.field("recipient_phone", "Recipient phone", input("tel", { placeholder: "+41 44 123 45 67" })),
      f.field("recipient_address", "Recipient address", input("text")),
      f.field("weight_kg", "Weight (kg)", num({ min: 0 })),
      f.field("length_m", "Length (m)", num({ min: 0 }), "optional"),
      f.field("width_m", "Width (m)", num({ min: 0 }), "optional"),
      f.field("height_m", "Height (m)", num({ min: 0 }), "optional"),
      f.field("sender_name", "Sender name", input("text"), "optional"),
      f.field("sender_phone", "Sender phone", input("tel"), "optional"),
      f.field("description", "Description", input("text"), "optional"),
      h("div", { class: "field" }, h("span", {}, " "), submit),
    );
    form.addEventListener("submit", async (e) => {
      e.preventDefault();
      submit.disabled = true;
      try {
        const parcel = await endpoints.createParcel(this.ctx.api, this.body());
        f.clear();
        form.reset();
        setChildren(
          this.notice,
          h(
            "p",
            { class: "card" },
            `Registered parcel ${parcel.tracking_code}. `,
            h("a", { href: `#/deliveries/new?parcel=${parcel.id}` }, "Plan its delivery"),
          ),
        );
        await this.list.reset();
      } catch (err) {
        f.show(err instanceof ApiError ? err.errors : { fields: {}, form: [String(err)] });
      } finally {
        submit.disabled = false;
      }
    });
    return h("section", { class: "card" }, h("h3", {}, "Register a parcel"), f.errors, form);
  }

  /** The form as the API expects it: numbers as numbers, empty optional numbers left out. */
  private body(): Record<string, unknown> {
    const out: Record<string, unknown> = {};
    for (const name of [
      "recipient_name",
      "recipient_phone",
      "recipient_address",
      "sender_name",
      "sender_phone",
      "description",
    ]) {
      out[name] = this.fields.value(name);
    }
    for (const name of ["weight_kg", "length_m", "width_m", "height_m"]) {
      const raw = this.fields.value(name);
      if (raw === "") {
        if (name === "weight_kg") out[name] = null;
        continue;
      }
      out[name] = Number(raw);
    }
    return out;
  }

  private row(p: Parcel): HTMLElement {
    const actions: HTMLElement[] = [];
    if (this.ctx.canAct && p.status === "registered") {
      actions.push(h("a", { class: "btn", href: `#/deliveries/new?parcel=${p.id}` }, "Plan delivery"));
    }
    if (this.ctx.canAct && CANCELLABLE.has(p.status)) {
      actions.push(
        h(
          "button",
          {
            type: "button",
            class: "btn danger",
            "aria-label": `Cancel parcel ${p.tracking_code}`,
            onclick: () => void this.cancel(p),
          },
          "Cancel",
        ),
      );
    }
    return h(
      "tr",
      { "data-parcel": p.tracking_code },
      h("td", {}, h("strong", {}, p.tracking_code), p.description ? h("div", { class: "muted" }, p.description) : null),
      h("td", {}, p.recipient_name, h("div", { class: "muted" }, p.recipient_phone)),
      h("td", {}, p.recipient_address),
      h("td", {}, `${p.weight_kg} kg`),
      h("td", {}, h("span", { class: `badge ${p.status}` }, humanize(p.status))),
      h("td", {}, fmtDateTime(p.created_at)),
      h("td", {}, h("div", { class: "row" }, ...actions)),
    );
  }

  private async cancel(p: Parcel): Promise<void> {
    const ok = await confirmDialog({
      title: `Cancel parcel ${p.tracking_code}?`,
      message: `The parcel for ${p.recipient_name} will not be delivered. This cannot be undone.`,
      confirmLabel: "Cancel parcel",
      tone: "abort",
    });
    if (!ok) return;
    try {
      await endpoints.cancelParcel(this.ctx.api, p.id);
      setChildren(this.notice, h("p", { class: "card" }, `Parcel ${p.tracking_code} cancelled.`));
    } catch (err) {
      setChildren(this.notice, h("p", { class: "card problem" }, err instanceof Error ? err.message : String(err)));
    }
    await this.list.load();
  }
}
