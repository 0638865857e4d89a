/**
 * Fleet: every vehicle with its link, operational status, battery and current delivery
 * with its progress. The list comes from `GET /api/fleet`, read again periodically and
 * whenever a delivery changes; link and battery follow the live stream in between.
 * Sorted by a click on a column header, filtered by name and status; a click on a
 * vehicle opens it on the live map. Admins put vehicles into maintenance and back.
 */

import { ApiError } from "../api/client";
import { endpoints } from "../api/endpoints";
import type { AppContext } from "../app";
import { type FleetVehicle, type OpsStatus, OpsStatusValues } from "../generated/contracts";
import type { FieldErrors } from "../lib/apiErrors";
import {
  DEFAULT_SORT,
  type FleetFilter,
  type FleetRow,
  type FleetSort,
  fleetRow,
  liveFacts,
  nextSort,
  visibleRows,
} from "../lib/fleet";
import { fmtClock, humanize } from "../lib/format";
import type { Screen } from "../router";
import { h, setChildren, setText } from "../ui/dom";
import { FleetTable } from "../ui/fleetTable";
import { input } from "../ui/form";
import { OpsControl } from "../ui/opsControl";

/** How often the fleet list (operational status, deliveries) is read again, ms. */
export const FLEET_REFRESH_MS = 5000;
/** Progress is a function of time: redrawn this often between updates, ms. */
const TICK_MS = 1000;

export class FleetScreen implements Screen {
  readonly el: HTMLElement;
  private readonly search = input("search", {
    placeholder: "vehicle name",
    "aria-label": "Filter vehicles by name",
  });
  private readonly status = h(
    "select",
    { "aria-label": "Filter by status" },
    h("option", { value: "" }, "Any status"),
    ...OpsStatusValues.map((s) => h("option", { value: s }, humanize(s))),
  );
  private readonly count = h("span", { class: "muted", role: "status", "aria-label": "Vehicles shown" });
  private readonly updated = h("span", { class: "muted" });
  private readonly problem = h("div", { role: "alert", "aria-label": "Fleet problems" });
  private readonly notice = h("div", { role: "status", "aria-label": "Fleet notice" });
  private readonly table: FleetTable;
  private entries: FleetVehicle[] = [];
  private loaded = false;
  private sort: FleetSort = DEFAULT_SORT;
  private seq = 0;
  private readonly timers: ReturnType<typeof setInterval>[] = [];
  private readonly unsubscribe: (() => void)[] = [];
  private reloadSoon: ReturnType<typeof setTimeout> | undefined;

  constructor(private readonly ctx: AppContext) {
    const isAdmin = ctx.user.role === "admin";
    this.table = new FleetTable({
      onSort: (key) => {
        this.sort = nextSort(this.sort, key);
        this.render();
      },
      onOpen: (id) => ctx.navigate(`#/live?vehicle=${id}`),
      actions: isAdmin
        ? (id, name) => {
            const control = new OpsControl(name, (update) => this.setOps(id, name, update.status, update.reason ?? ""));
            return { el: control.el, update: (row: FleetRow) => control.update(row.ops) };
          }
        : null,
    });
    this.search.addEventListener("input", () => this.render());
    this.status.addEventListener("change", () => this.render());
    this.el = h(
      "div",
      { class: "page" },
      h("h2", {}, "Fleet"),
      this.problem,
      this.notice,
      h(
        "div",
        { class: "card" },
        h("div", { class: "row" }, this.search, this.status, h("span", { class: "grow" }), this.count, this.updated),
        this.table.table,
      ),
    );
  }

  mounted(): void {
    this.render();
    void this.load();
    this.timers.push(
      setInterval(() => void this.load(), FLEET_REFRESH_MS),
      setInterval(() => this.render(), TICK_MS),
    );
    this.unsubscribe.push(
      this.ctx.store.addListener({
        vehicles: (ids) => {
          if (this.entries.some((e) => ids.has(e.vehicle.id))) this.render();
        },
        // A delivery started, landed or ended: the operational status follows it.
        delivery: () => this.loadSoon(),
      }),
    );
  }

  destroy(): void {
    this.timers.forEach(clearInterval);
    clearTimeout(this.reloadSoon);
    for (const u of this.unsubscribe) u();
    this.seq += 1; // an answer still on its way draws nothing
  }

  private loadSoon(): void {
    clearTimeout(this.reloadSoon);
    this.reloadSoon = setTimeout(() => void this.load(), 200);
  }

  async load(): Promise<void> {
    const seq = ++this.seq;
    try {
      const entries = await endpoints.fleet(this.ctx.api);
      if (seq !== this.seq) return;
      this.entries = entries;
      this.loaded = true;
      this.table.retain(new Set(entries.map((e) => e.vehicle.id)));
      setChildren(this.problem);
      setText(this.updated, `· updated ${fmtClock(new Date().toISOString())}`);
      this.render();
    } catch (err) {
      if (seq !== this.seq) return;
      const message = err instanceof Error ? err.message : String(err);
      setChildren(this.problem, h("p", { class: "card problem" }, `The fleet cannot be read: ${message}`));
    }
  }

  private filter(): FleetFilter {
    return { text: this.search.value, ops: this.status.value as OpsStatus | "" };
  }

  private rows(): FleetRow[] {
    const now = Date.now();
    return this.entries.map((e) => {
      const live = this.ctx.store.vehicles.get(e.vehicle.id);
      return fleetRow(e, live ? liveFacts(live, this.ctx.store.isStale(live)) : null, now);
    });
  }

  private render(): void {
    const all = this.rows();
    const shown = visibleRows(all, this.filter(), this.sort);
    this.table.setSort(this.sort);
    const empty = !this.loaded ? "loading…" : all.length ? "No vehicle matches the filter." : "No vehicles registered.";
    this.table.show(shown, empty);
    setText(this.count, this.loaded ? `${shown.length} of ${all.length} vehicles` : "");
  }

  private async setOps(
    id: number,
    name: string,
    status: "available" | "maintenance",
    reason: string,
  ): Promise<FieldErrors | null> {
    try {
      const v = await endpoints.setOpsStatus(this.ctx.api, id, { status, reason });
      setChildren(
        this.notice,
        h(
          "p",
          { class: "card" },
          v.ops_status === "maintenance"
            ? `${v.name} is in maintenance: ${v.ops_reason}`
            : `${v.name} is ${humanize(v.ops_status).toLowerCase()}.`,
        ),
      );
      await this.load();
      return null;
    } catch (err) {
      setChildren(this.notice);
      const errors: FieldErrors =
        err instanceof ApiError ? err.errors : { fields: {}, form: [err instanceof Error ? err.message : String(err)] };
      return {
        fields: errors.fields,
        form: errors.form.map((m) => `${name} is unchanged: ${m}`),
      };
    }
  }
}
