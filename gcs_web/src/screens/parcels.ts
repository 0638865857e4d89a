/**
 * Parcels: register (errors next to their fields), list, search, cancel. A parcel given a
 * destination pad waits in the dispatch queue (the Dispatch screen), most urgent first by
 * its priority; an operator changes both on a parcel the queue can still take.
 */

import { ApiError } from "../api/client";
import { endpoints } from "../api/endpoints";
import type { Pad, Parcel } from "../api/types";
import type { AppContext } from "../app";
import { type ParcelStatus, ParcelStatusValues } from "../generated/contracts";
import { fmtDateTime, humanize } from "../lib/format";
import {
  canEditDispatch,
  dispatchCells,
  dispatchChanges,
  dispatchFields,
  isQueued,
  type Option,
  PRIORITY,
  padOptions,
  queueNote,
} from "../lib/parcels";
import type { Screen } from "../router";
import { confirmDialog } from "../ui/dialog";
import { h, setChildren } from "../ui/dom";
import { FormFields, input } from "../ui/form";
import { PagedTable } from "../ui/pagedTable";

const STATUSES = ["", ...ParcelStatusValues];
const CANCELLABLE: ReadonlySet<ParcelStatus> = new Set(["registered", "assigned"]);
const COLUMNS = [
  "Tracking",
  "Recipient",
  "Address",
  "Weight",
  "Destination pad",
  "Priority",
  "Status",
  "Registered",
  "",
];

function fillSelect(select: HTMLSelectElement, options: readonly Option[], selected: string): void {
  setChildren(select, ...options.map((o) => h("option", { value: o.value, selected: o.value === selected }, o.label)));
  select.value = selected;
}

function priorityInput(value: number): HTMLInputElement {
  return input("number", { step: 1, min: PRIORITY.min, max: PRIORITY.max, value });
}

/** A number field's text, or "?" when the browser could not read it (its value is then ""). */
function rawNumber(el: HTMLInputElement | HTMLSelectElement | HTMLTextAreaElement): string {
  return el instanceof HTMLInputElement && el.validity.badInput ? "?" : el.value;
}

function problem(err: unknown): string {
  return err instanceof Error ? err.message : String(err);
}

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
  private readonly padSelect = h("select", {});
  private pads = new Map<number, Pad>();
  /** The open pad-and-priority editor, one at a time: its parcel and its table row. */
  private editing: { id: number; row: HTMLElement } | null = null;
  private debounce: ReturnType<typeof setTimeout> | undefined;

  constructor(private readonly ctx: AppContext) {
    this.list = new PagedTable<Parcel>({
      label: "Parcels",
      columns: COLUMNS,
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
    // The pads first: the list shows each parcel's pad by name.
    void this.loadPads().then(() => this.list.load());
  }

  private async loadPads(): Promise<void> {
    try {
      const pads = await endpoints.pads(this.ctx.api);
      this.pads = new Map(pads.map((p) => [p.id, p]));
    } catch (err) {
      setChildren(
        this.notice,
        h("p", { class: "card problem" }, `The destination pads cannot be read: ${problem(err)}`),
      );
    }
    fillSelect(this.padSelect, padOptions([...this.pads.values()]), this.padSelect.value);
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
      f.field("destination_pad_id", "Destination pad", this.padSelect, "a pad queues it for dispatch"),
      f.field(
        "priority",
        "Priority",
        priorityInput(PRIORITY.default),
        `${PRIORITY.min}…${PRIORITY.max}; higher goes first`,
      ),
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
            `Registered parcel ${parcel.tracking_code}. ${queueNote(parcel, this.pads)} `,
            isQueued(parcel) ? h("a", { href: "#/dispatch" }, "Open Dispatch") : null,
            isQueued(parcel) ? " or " : null,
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
    return {
      ...out,
      ...dispatchFields(this.fields.value("destination_pad_id"), rawNumber(this.fields.control("priority"))),
    };
  }

  private row(p: Parcel): HTMLElement {
    const actions: HTMLElement[] = [];
    if (this.ctx.canAct && canEditDispatch(p.status)) {
      actions.push(
        h(
          "button",
          {
            type: "button",
            class: "btn",
            "aria-label": `Pad & priority of ${p.tracking_code}`,
            onclick: (e: Event) => this.edit(p, (e.currentTarget as HTMLElement).closest("tr")),
          },
          "Pad & priority",
        ),
      );
    }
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
    const cells = dispatchCells(p, this.pads);
    return h(
      "tr",
      { "data-parcel": p.tracking_code },
      h("td", {}, h("strong", {}, p.tracking_code), p.description ? h("div", { class: "muted" }, p.description) : null),
      h("td", {}, p.recipient_name, h("div", { class: "muted" }, p.recipient_phone)),
      h("td", {}, p.recipient_address),
      h("td", { "data-field": "weight" }, `${p.weight_kg} kg`),
      h("td", { "data-field": "pad", title: queueNote(p, this.pads) }, cells.pad),
      h("td", { "data-field": "priority" }, cells.priority),
      h("td", {}, h("span", { class: `badge ${p.status}` }, humanize(p.status))),
      h("td", {}, fmtDateTime(p.created_at)),
      h("td", {}, h("div", { class: "row actions" }, ...actions)),
    );
  }

  /** The pad-and-priority editor under the parcel's row; a second press closes it. */
  private edit(p: Parcel, row: Element | null): void {
    const open = this.editing?.row.isConnected ? this.editing : null;
    this.closeEditor();
    if (!row || open?.id === p.id) return;
    const f = new FormFields();
    const pad = h("select", {});
    const current = p.destination_pad_id;
    fillSelect(pad, padOptions([...this.pads.values()], current), current === null ? "" : String(current));
    const priority = priorityInput(p.priority);
    const save = h("button", { type: "submit", class: "btn primary" }, "Save");
    const close = h("button", { type: "button", class: "btn", onclick: () => this.closeEditor() }, "Close");
    const form = h(
      "form",
      { class: "grid", "aria-label": `Pad and priority of ${p.tracking_code}`, novalidate: true },
      f.field("destination_pad_id", "Destination pad", pad),
      f.field("priority", "Priority", priority, `${PRIORITY.min}…${PRIORITY.max}; higher goes first`),
      h("div", { class: "field" }, h("span", {}, " "), h("div", { class: "row" }, save, close)),
    );
    form.addEventListener("keydown", (e) => {
      if (e.key === "Escape") this.closeEditor();
    });
    form.addEventListener("submit", async (e) => {
      e.preventDefault();
      const body = dispatchChanges(p, pad.value, rawNumber(priority));
      if (Object.keys(body).length === 0) {
        this.closeEditor();
        return;
      }
      save.disabled = true;
      try {
        const changed = await endpoints.updateParcel(this.ctx.api, p.id, body);
        this.closeEditor();
        setChildren(
          this.notice,
          h("p", { class: "card" }, `Parcel ${changed.tracking_code} changed. ${queueNote(changed, this.pads)}`),
        );
        await this.list.load();
      } catch (err) {
        f.show(err instanceof ApiError ? err.errors : { fields: {}, form: [problem(err)] });
      } finally {
        save.disabled = false;
      }
    });
    const editor = h("tr", { class: "parcel-edit" }, h("td", { colspan: COLUMNS.length }, f.errors, form));
    row.after(editor);
    this.editing = { id: p.id, row: editor };
    pad.focus();
  }

  private closeEditor(): void {
    this.editing?.row.remove();
    this.editing = null;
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
      setChildren(this.notice, h("p", { class: "card problem" }, problem(err)));
    }
    await this.list.load();
  }
}
