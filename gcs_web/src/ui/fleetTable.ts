/**
 * The fleet table: one row per vehicle, updated in place (text only changes when the
 * value does, rows move only when the order does), columns sorted by a click on their
 * header, a click on a row opens the vehicle on the live map.
 */

import type { FleetRow, FleetSort, FleetSortKey } from "../lib/fleet";
import { DASH, fmtNumber, fmtPercent, humanize } from "../lib/format";
import { h, setChildren, setText, toggleClass } from "./dom";

const COLUMNS: { key: FleetSortKey; label: string }[] = [
  { key: "name", label: "Vehicle" },
  { key: "link", label: "Link" },
  { key: "ops", label: "Status" },
  { key: "battery", label: "Battery" },
  { key: "delivery", label: "Delivery" },
  { key: "progress", label: "Progress" },
];

/** A low battery is shown as an alert, as in the live map's panel. */
const LOW_BATTERY_PCT = 25;

export interface FleetTableOptions {
  onSort: (key: FleetSortKey) => void;
  /** A click on the row (not on a control in it). */
  onOpen: (id: number) => void;
  /** The admin's controls of a row, or null for everyone else. */
  actions: ((id: number, name: string) => { el: HTMLElement; update(row: FleetRow): void }) | null;
}

class RowView {
  readonly el: HTMLTableRowElement;
  private readonly name = h("a", {});
  private readonly disabled = h("span", { class: "badge bad", hidden: true }, "disabled");
  private readonly link = h("span", { class: "badge" });
  private readonly ops = h("span", { class: "badge" });
  private readonly reason = h("div", { class: "muted", "data-field": "reason" });
  private readonly battery = h("td", { "data-field": "battery" });
  private readonly delivery = h("td", { "data-field": "delivery" });
  private readonly bar = h("progress", { max: 1, value: 0 });
  private readonly percent = h("span", {});
  private readonly actions: { el: HTMLElement; update(row: FleetRow): void } | null;
  private deliveryShown: string | null = null;
  private nameShown: string | null = null;

  constructor(row: FleetRow, opts: FleetTableOptions) {
    this.actions = opts.actions ? opts.actions(row.id, row.name) : null;
    this.name.setAttribute("href", `#/live?vehicle=${row.id}`);
    this.el = h(
      "tr",
      { "data-vehicle": row.id, class: "clickable" },
      h("td", { "data-field": "name" }, h("strong", {}, this.name), " ", this.disabled),
      h("td", { "data-field": "link" }, this.link),
      h("td", { "data-field": "ops" }, this.ops, this.reason),
      this.battery,
      this.delivery,
      h("td", { "data-field": "progress" }, this.bar, " ", this.percent),
      this.actions ? h("td", { class: "actions" }, this.actions.el) : null,
    );
    this.el.addEventListener("click", (e) => {
      const target = e.target as Element | null;
      if (target?.closest("a, button, input, select, textarea, form")) return;
      opts.onOpen(row.id);
    });
  }

  update(row: FleetRow): void {
    if (row.name !== this.nameShown) {
      this.nameShown = row.name;
      setText(this.name, row.name);
      this.el.setAttribute("aria-label", `Vehicle ${row.name}`);
      this.bar.setAttribute("aria-label", `Progress of ${row.name}`);
    }
    this.disabled.hidden = !row.disabled;
    setText(this.link, row.latencyMs !== null ? `${row.link} · ${fmtNumber(row.latencyMs, 0, "ms")}` : row.link);
    this.link.className = `badge ${row.link}`;
    setText(this.ops, humanize(row.ops));
    this.ops.className = `badge ${row.ops}`;
    setText(this.reason, row.ops === "maintenance" ? row.opsReason : "");
    setText(this.battery, fmtPercent(row.battery));
    toggleClass(this.battery, "alert", row.battery !== null && row.battery < LOW_BATTERY_PCT);
    const delivery = row.deliveryId === null ? "" : `${row.deliveryId} ${row.deliveryStatus ?? ""}`;
    if (delivery !== this.deliveryShown) {
      this.deliveryShown = delivery;
      setChildren(
        this.delivery,
        row.deliveryId === null
          ? DASH
          : h("a", { href: `#/deliveries/${row.deliveryId}` }, `#${row.deliveryId} · ${humanize(row.deliveryStatus)}`),
      );
    }
    if (this.bar.hidden !== (row.progress === null)) this.bar.hidden = row.progress === null;
    if (row.progress !== null && this.bar.value !== row.progress) this.bar.value = row.progress;
    setText(
      this.percent,
      row.progress !== null ? fmtPercent(row.progress * 100) : row.deliveryId !== null ? "not started" : DASH,
    );
    this.actions?.update(row);
  }
}

export class FleetTable {
  readonly table: HTMLTableElement;
  private readonly body = h("tbody", {});
  private readonly headers = new Map<FleetSortKey, HTMLTableCellElement>();
  private readonly rows = new Map<number, RowView>();
  private readonly columns: number;
  private shown: number[] = [];
  private emptyText: string | null = null;

  constructor(private readonly opts: FleetTableOptions) {
    const head = h("tr", {});
    for (const c of COLUMNS) {
      const th = h(
        "th",
        { scope: "col", "data-sort": c.key },
        h(
          "button",
          { type: "button", class: "sort", onclick: () => opts.onSort(c.key) },
          c.label,
          h("span", { class: "arrow", "aria-hidden": "true" }),
        ),
      );
      this.headers.set(c.key, th);
      head.append(th);
    }
    if (opts.actions) head.append(h("th", { scope: "col" }, "Maintenance"));
    this.columns = head.childElementCount;
    this.table = h("table", { class: "list fleet", "aria-label": "Fleet" }, h("thead", {}, head), this.body);
  }

  setSort(sort: FleetSort): void {
    for (const [key, th] of this.headers) {
      const on = key === sort.key;
      th.setAttribute("aria-sort", on ? (sort.dir === "asc" ? "ascending" : "descending") : "none");
      setText(th.querySelector(".arrow")!, on ? (sort.dir === "asc" ? " ▲" : " ▼") : "");
    }
  }

  /** Show these rows in this order; `empty` is what the table says when there are none. */
  show(rows: readonly FleetRow[], empty: string): void {
    const ids = rows.map((r) => r.id);
    for (const row of rows) {
      let view = this.rows.get(row.id);
      if (!view) {
        view = new RowView(row, this.opts);
        this.rows.set(row.id, view);
      }
      view.update(row);
    }
    const sameOrder = ids.length === this.shown.length && ids.every((id, i) => id === this.shown[i]);
    if (sameOrder && (ids.length > 0 || this.emptyText === empty)) return;
    this.shown = ids;
    this.emptyText = ids.length ? null : empty;
    if (!ids.length) {
      setChildren(this.body, h("tr", {}, h("td", { colspan: this.columns, class: "muted" }, empty)));
      return;
    }
    // Move only the rows out of place: a row that stays keeps its focus (a reason being typed).
    const wanted = new Set(ids);
    for (const child of [...this.body.children]) {
      if (!wanted.has(Number((child as HTMLElement).dataset.vehicle))) child.remove();
    }
    ids.forEach((id, i) => {
      const el = this.rows.get(id)?.el;
      if (el && this.body.children[i] !== el) this.body.insertBefore(el, this.body.children[i] ?? null);
    });
  }

  /** Forget rows of vehicles no longer listed. */
  retain(ids: ReadonlySet<number>): void {
    for (const id of this.rows.keys()) if (!ids.has(id)) this.rows.delete(id);
  }
}
