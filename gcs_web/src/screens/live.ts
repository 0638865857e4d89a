/**
 * Live map: every vehicle with heading, state colour and trail, each active route
 * with its numbered points and home pad, and a panel per vehicle beside the map. Under them,
 * the zones in force now and the known obstacles, drawn as on the planning map.
 * Opened on one vehicle (`#/live?vehicle=ID`, as the fleet screen does), the map centres
 * on it and highlights it and its panel.
 */

import L from "leaflet";
import { endpoints } from "../api/endpoints";
import type { Delivery } from "../api/types";
import type { AppContext } from "../app";
import { activeAt } from "../lib/zones";
import type { Screen } from "../router";
import { h, setChildren } from "../ui/dom";
import { createBaseMap } from "../ui/map";
import { RouteLayer } from "../ui/routeLayer";
import { VehicleLayer } from "../ui/vehicleLayer";
import { VehiclePanel } from "../ui/vehiclePanel";
import { ZoneLayer } from "../ui/zoneLayer";

/** The zoom a vehicle in focus is shown at, at least. */
const FOCUS_ZOOM = 18;
/**
 * How often the zones are read again: a zone stored elsewhere, or one whose active window
 * opens or closes, shows within this long (the live stream carries no zone changes).
 */
const ZONE_REFRESH_MS = 60_000;

export class LiveScreen implements Screen {
  readonly el: HTMLElement;
  private readonly mapEl = h("div", { class: "map", role: "application", "aria-label": "Live map" });
  private readonly list = h("div", { "aria-label": "Vehicles" });
  private readonly actions = h("div", { class: "row" });
  private map: L.Map | null = null;
  private vehicles: VehicleLayer | null = null;
  private zones: ZoneLayer | null = null;
  private zoneTimer: number | undefined;
  private readonly panels = new Map<number, VehiclePanel>();
  private readonly routes = new Map<number, RouteLayer>();
  private readonly deliveries = new Map<number, Delivery | null>();
  private fitted: boolean;
  /** The vehicle in focus not yet centred on its live position (it has none yet). */
  private centreOn: number | null;
  private selected: number | null = null;
  private readonly unsubscribe: (() => void)[] = [];

  constructor(
    private readonly ctx: AppContext,
    private readonly focus: number | null = null,
  ) {
    this.fitted = focus !== null;
    this.centreOn = focus;
    this.el = h(
      "div",
      { class: "split" },
      this.mapEl,
      h("aside", { class: "side", "aria-label": "Vehicle panel" }, h("h2", {}, "Vehicles"), this.actions, this.list),
    );
  }

  mounted(): void {
    const home = this.ctx.vehicles.all()[0]?.home;
    this.map = createBaseMap(this.mapEl, this.ctx.config, home ? [home.lat, home.lon] : undefined);
    // Added before the vehicles and routes, so its shapes lie under them.
    this.zones = new ZoneLayer(this.map);
    void this.loadZones();
    this.zoneTimer = window.setInterval(() => void this.loadZones(), ZONE_REFRESH_MS);
    this.vehicles = new VehicleLayer(
      this.map,
      this.ctx.store,
      (id) => this.ctx.vehicles.name(id),
      (id) => this.select(id),
    );
    this.map.once("dragstart", () => {
      this.centreOn = null; // the operator moves the map: no jump to a late first position
    });
    this.syncPanels();
    this.vehicles.updateAll();
    if (this.focus !== null) this.select(this.focus, false);
    this.refresh(new Set(this.ctx.store.vehicles.keys()));
    this.centreFocus();
    this.unsubscribe.push(
      this.ctx.store.addListener({ vehicles: (ids) => this.refresh(ids) }),
      this.ctx.vehicles.onChange(() => {
        for (const p of this.panels.values()) p.setName(this.ctx.vehicles.name(p.vehicleId));
        this.syncPanels();
        this.refresh(new Set(this.panels.keys()));
        this.centreFocus();
      }),
    );
  }

  destroy(): void {
    for (const u of this.unsubscribe) u();
    window.clearInterval(this.zoneTimer);
    this.zones?.destroy();
    this.zones = null;
    this.vehicles?.destroy();
    this.map?.remove();
  }

  private refresh(ids: ReadonlySet<number>): void {
    this.vehicles?.update(ids);
    for (const id of ids) {
      const v = this.ctx.store.vehicles.get(id);
      if (!v) continue;
      let panel = this.panels.get(id);
      if (!panel) {
        this.syncPanels();
        panel = this.panels.get(id);
      }
      const deliveryId = v.telemetry?.delivery_id ?? v.presence?.delivery_id ?? null;
      const delivery = deliveryId ? this.delivery(deliveryId) : null;
      const vehicle = this.ctx.vehicles.get(id);
      panel?.update(v, { destination: delivery?.points.at(-1) ?? null, home: vehicle?.home ?? null });
    }
    if (this.centreOn !== null && ids.has(this.centreOn)) this.centreFocus();
    this.fit();
    this.syncRoutes();
  }

  /** The zones in force now and the obstacles; on a failed read the last ones drawn stay. */
  private async loadZones(): Promise<void> {
    let page: Awaited<ReturnType<typeof endpoints.zones>>;
    try {
      page = await endpoints.zones(this.ctx.api);
    } catch {
      return;
    }
    const now = new Date();
    this.zones?.show(page.items.filter((z) => activeAt(z, now)));
  }

  /** Frame the vehicles once: where they fly, else their home pads. */
  private fit(): void {
    if (this.fitted || !this.map) return;
    const points = this.ctx.vehicles.all().map((v) => L.latLng(v.home.lat, v.home.lon));
    const flying = this.vehicles?.bounds();
    if (flying) points.push(flying.getNorthEast(), flying.getSouthWest());
    if (!points.length) return;
    this.map.fitBounds(L.latLngBounds(points), { maxZoom: 18, padding: [80, 80] });
    this.fitted = true;
  }

  /** Centre on the vehicle in focus: its live position, else (until it has one) its home pad. */
  private centreFocus(): void {
    if (this.centreOn === null || !this.map) return;
    const zoom = Math.max(this.map.getZoom(), FOCUS_ZOOM);
    const pos = this.vehicles?.position(this.centreOn);
    if (pos) {
      this.map.setView(pos, zoom, { animate: false });
      this.centreOn = null;
      return;
    }
    const home = this.ctx.vehicles.get(this.centreOn)?.home;
    if (home) this.map.setView([home.lat, home.lon], zoom, { animate: false });
  }

  /** The delivery's route, fetched once; null while loading or when it cannot be read. */
  private delivery(id: number): Delivery | null {
    if (!this.deliveries.has(id)) {
      this.deliveries.set(id, null);
      endpoints
        .delivery(this.ctx.api, id)
        .then((d) => {
          this.deliveries.set(id, d);
          this.syncRoutes();
        })
        .catch(() => this.deliveries.delete(id));
    }
    return this.deliveries.get(id) ?? null;
  }

  private syncRoutes(): void {
    if (!this.map) return;
    const active = new Set<number>();
    for (const v of this.ctx.store.vehicles.values()) {
      const id = v.telemetry?.delivery_id ?? v.presence?.delivery_id;
      if (id) active.add(id);
    }
    for (const [id, layer] of this.routes) {
      if (!active.has(id)) {
        layer.destroy();
        this.routes.delete(id);
      }
    }
    for (const id of active) {
      const d = this.deliveries.get(id);
      if (!d || this.routes.has(id)) continue;
      const layer = new RouteLayer(this.map);
      layer.show(d.points, this.ctx.vehicles.get(d.vehicle_id)?.home ?? null, `${d.vehicle_name} · `);
      this.routes.set(id, layer);
    }
  }

  private syncPanels(): void {
    const ids = new Set<number>([...this.ctx.vehicles.all().map((v) => v.id), ...this.ctx.store.vehicles.keys()]);
    let changed = false;
    for (const id of ids) {
      if (this.panels.has(id)) continue;
      const panel = new VehiclePanel(id, this.ctx.vehicles.name(id), this.ctx.store, (vid) => this.select(vid));
      panel.setSelected(id === this.selected);
      this.panels.set(id, panel);
      changed = true;
    }
    if (!changed && this.list.childElementCount) return;
    const sorted = [...this.panels.values()].sort((a, b) =>
      this.ctx.vehicles.name(a.vehicleId).localeCompare(this.ctx.vehicles.name(b.vehicleId)),
    );
    setChildren(
      this.list,
      ...(sorted.length ? sorted.map((p) => p.el) : [h("p", { class: "muted" }, "No vehicles registered.")]),
    );
  }

  private select(id: number, pan = true): void {
    this.selected = id;
    for (const p of this.panels.values()) p.setSelected(p.vehicleId === id);
    this.vehicles?.setFocused(id);
    this.panels.get(id)?.el.scrollIntoView({ block: "nearest" });
    const pos = pan ? this.vehicles?.position(id) : null;
    if (pos) this.map?.panTo(pos);
    const v = this.ctx.store.vehicles.get(id);
    const deliveryId = v?.telemetry?.delivery_id ?? v?.presence?.delivery_id ?? null;
    setChildren(
      this.actions,
      deliveryId
        ? h(
            "a",
            { class: "btn primary", href: `#/deliveries/${deliveryId}` },
            `Open delivery #${deliveryId} (${this.ctx.vehicles.name(id)})`,
          )
        : h("span", { class: "muted" }, `${this.ctx.vehicles.name(id)} has no active delivery`),
    );
  }
}
