/** History: deliveries filtered by status, vehicle and date, newest first. */

import { endpoints } from "../api/endpoints";
import type { DeliverySummary } from "../api/types";
import type { AppContext } from "../app";
import { DeliveryStatusValues } from "../generated/contracts";
import { ENDED_DELIVERIES } from "../lib/commands";
import { fmtDateTime, fmtDistance, fmtNumber, humanize } from "../lib/format";
import type { Screen } from "../router";
import { h, setChildren } from "../ui/dom";
import { PagedTable } from "../ui/pagedTable";

const STATUSES = ["", ...DeliveryStatusValues];

/** A date input's day as the ISO instant of its local midnight (or the next one for "to"). */
export function dayBound(value: string, end: boolean): string | null {
  if (!/^\d{4}-\d{2}-\d{2}$/.test(value)) return null;
  const [y, m, d] = value.split("-").map(Number);
  return new Date(y, m - 1, d + (end ? 1 : 0)).toISOString();
}

export class HistoryScreen implements Screen {
  readonly el: HTMLElement;
  private readonly status = h(
    "select",
    { id: "h-status" },
    ...STATUSES.map((s) => h("option", { value: s }, s ? humanize(s) : "Any status")),
  );
  private readonly vehicle = h("select", { id: "h-vehicle" });
  private readonly from = h("input", { type: "date", id: "h-from" });
  private readonly to = h("input", { type: "date", id: "h-to" });
  private readonly list: PagedTable<DeliverySummary>;
  private readonly unsubscribe: (() => void)[] = [];

  constructor(private readonly ctx: AppContext) {
    this.list = new PagedTable<DeliverySummary>({
      label: "Deliveries",
      columns: ["#", "Parcel", "Vehicle", "Status", "Created", "Started", "Ended", "Route", "Landing error", ""],
      empty: "no deliveries",
      previous: "‹ Newer",
      next: "Older ›",
      fetch: (limit, offset) =>
        endpoints.deliveries(this.ctx.api, {
          status: this.status.value,
          vehicle_id: this.vehicle.value,
          created_from: dayBound(this.from.value, false),
          created_to: dayBound(this.to.value, true),
          limit,
          offset,
        }),
      row: (d) => this.row(d),
    });
    for (const el of [this.status, this.vehicle, this.from, this.to]) {
      el.addEventListener("change", () => void this.list.reset());
    }
    const label = (id: string, text: string, el: HTMLElement) =>
      h("div", { class: "field" }, h("label", { for: id }, text), el);
    this.el = h(
      "div",
      { class: "page" },
      h("h2", {}, "Delivery history"),
      h(
        "div",
        { class: "card row", role: "search", "aria-label": "Filter deliveries" },
        label("h-status", "Status", this.status),
        label("h-vehicle", "Vehicle", this.vehicle),
        label("h-from", "From", this.from),
        label("h-to", "To", this.to),
        h("span", { class: "grow" }),
        ...this.list.controls,
      ),
      this.list.table,
    );
  }

  mounted(): void {
    this.fillVehicles();
    this.unsubscribe.push(this.ctx.vehicles.onChange(() => this.fillVehicles()));
    void this.list.load();
  }

  destroy(): void {
    for (const u of this.unsubscribe) u();
  }

  private fillVehicles(): void {
    const current = this.vehicle.value;
    setChildren(
      this.vehicle,
      h("option", { value: "" }, "Any vehicle"),
      ...this.ctx.vehicles.all().map((v) => h("option", { value: v.id }, v.name)),
    );
    this.vehicle.value = current;
  }

  private row(d: DeliverySummary): HTMLElement {
    const active = !ENDED_DELIVERIES.has(d.status);
    return h(
      "tr",
      { "data-delivery": d.id },
      h("td", {}, `#${d.id}`),
      h("td", {}, d.tracking_code),
      h("td", {}, d.vehicle_name),
      h(
        "td",
        {},
        h("span", { class: `badge ${d.status}` }, humanize(d.status)),
        d.result ? h("div", { class: "muted" }, d.result) : null,
      ),
      h("td", {}, fmtDateTime(d.created_at)),
      h("td", {}, fmtDateTime(d.started_at)),
      h("td", {}, fmtDateTime(d.ended_at)),
      h("td", {}, fmtDistance(d.route_length_m)),
      h("td", {}, fmtNumber(d.landing_error_m, 2, "m")),
      h(
        "td",
        {},
        h(
          "div",
          { class: "row" },
          h("a", { class: "btn", href: `#/history/${d.id}`, "aria-label": `Replay delivery ${d.id}` }, "Replay"),
          active
            ? h("a", { class: "btn", href: `#/deliveries/${d.id}`, "aria-label": `Open delivery ${d.id}` }, "Open")
            : null,
        ),
      ),
    );
  }
}
