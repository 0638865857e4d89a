/**
 * New delivery: pick a parcel and a vehicle, place delivery points by clicking the map
 * (drag to move, edit altitudes AMSL, delete) or import a QGroundControl .plan or a
 * GeoJSON line (read by the GCS), and see
 * legs, distance, flight time and battery against the vehicle's limits before saving.
 * Zones and obstacles lie under the route; a leg the GCS finds in one is drawn red,
 * "Plan around" asks the GCS for the shortest route clear of them (ui/zonePanel draws, edits
 * and deletes zones; the route is checked again after each change).
 */

import L from "leaflet";
import { ApiError } from "../api/client";
import { endpoints } from "../api/endpoints";
import type { Parcel, Vehicle } from "../api/types";
import type { AppContext } from "../app";
import type { GeoPoint } from "../generated/contracts";
import {
  addPoint,
  insertionIndex,
  movePoint,
  pointRole,
  type Route,
  type RouteLimits,
  validateRoute,
} from "../lib/route";
import { type LegViolation, legViolations, violatingLegs } from "../lib/zones";
import type { Screen } from "../router";
import { h, setChildren } from "../ui/dom";
import { estimateView, routeLimits } from "../ui/estimateSummary";
import { createBaseMap } from "../ui/map";
import { altitudeFieldId, drawPointTable } from "../ui/pointTable";
import { homeIcon, pointIcon, pointTitle } from "../ui/routeLayer";
import { ZoneLayer } from "../ui/zoneLayer";
import { ZonePanel } from "../ui/zonePanel";

/** Default height of new points above the start pad, m (a safe transit height). */
const DEFAULT_TRANSIT_HEIGHT_M = 30;
/** Quiet time after an edit before the route is checked against the zones, ms. */
const ZONE_CHECK_DELAY_MS = 300;

export class NewDeliveryScreen implements Screen {
  readonly el: HTMLElement;
  private route: Route = [];
  private readonly undo: Route[] = [];
  private selectedPoint: number | null = null;
  /** The GCS's objections to the last save, per point index; cleared by any edit. */
  private readonly serverIssues = new Map<number, string[]>();
  private parcels: Parcel[] = [];
  private readonly limits: RouteLimits;
  private map: L.Map | null = null;
  private readonly layer = L.layerGroup();
  private readonly mapEl = h("div", {
    class: "map",
    role: "application",
    "aria-label": "Route map: click to add a delivery point",
  });
  private readonly parcelSel = h("select", { id: "nd-parcel" });
  private readonly vehicleSel = h("select", { id: "nd-vehicle" });
  private readonly altInput = h("input", { id: "nd-alt", type: "number", step: "0.5" });
  // Landing settings of the delivery (skydrop_contracts.link.LandingSettings), defaults as the GCS's.
  private readonly visionInput = h("input", { id: "nd-vision", type: "checkbox", checked: true });
  private readonly notFoundSel = h(
    "select",
    { id: "nd-notfound" },
    h("option", { value: "position_land" }, "land on the point"),
    h("option", { value: "search" }, "search around the point"),
  );
  private readonly toleranceInput = h("input", {
    id: "nd-tolerance",
    type: "number",
    step: "0.1",
    min: "0.1",
    value: "0.5",
  });
  private readonly markerSizeInput = h("input", {
    id: "nd-marker",
    type: "number",
    step: "0.1",
    min: "0.1",
    value: "1.5",
  });
  private readonly pointsBody = h("tbody", {});
  private readonly summary = h("div", { "aria-label": "Estimate", role: "region" });
  private readonly errors = h("div", { class: "form-errors", role: "alert" });
  private readonly saveBtn = h("button", { type: "button", class: "btn primary" }, "Save delivery");
  private readonly unsubscribe: (() => void)[] = [];
  private zoneLayer: ZoneLayer | null = null;
  private zonePanel: ZonePanel | null = null;
  private readonly zoneSlot = h("div", {});
  /** The GCS's zone check of the current route: legs that meet a zone. */
  private violations: LegViolation[] = [];
  private checkTimer: ReturnType<typeof setTimeout> | null = null;
  private checkSeq = 0;
  private readonly airspace = h("div", { role: "region", "aria-label": "Airspace check" });

  constructor(
    private readonly ctx: AppContext,
    private readonly parcelId: number | null,
  ) {
    this.limits = routeLimits(ctx.config);
    const fileInput = h("input", {
      type: "file",
      accept: ".plan,.geojson,.json,application/json,application/geo+json",
      id: "nd-plan",
    });
    fileInput.addEventListener("change", () => void this.importPlan(fileInput));
    this.vehicleSel.addEventListener("change", () => this.onVehicle());
    this.parcelSel.addEventListener("change", () => this.render());
    this.saveBtn.addEventListener("click", () => void this.save());
    const undoBtn = h("button", { type: "button", class: "btn", onclick: () => this.popUndo() }, "Undo");
    const clearBtn = h("button", { type: "button", class: "btn", onclick: () => this.edit(() => []) }, "Clear route");
    const planBtn = h("button", { type: "button", class: "btn", onclick: () => void this.planAround() }, "Plan around");
    this.el = h(
      "div",
      { class: "split" },
      this.mapEl,
      h(
        "aside",
        { class: "side", "aria-label": "New delivery" },
        h("h2", {}, "New delivery"),
        ctx.canAct ? null : h("p", { class: "problem" }, "Viewers cannot plan deliveries."),
        h("div", { class: "field" }, h("label", { for: "nd-parcel" }, "Parcel"), this.parcelSel),
        h("div", { class: "field" }, h("label", { for: "nd-vehicle" }, "Vehicle"), this.vehicleSel),
        h("div", { class: "field" }, h("label", { for: "nd-alt" }, "Altitude for new points (m AMSL)"), this.altInput),
        h(
          "p",
          { class: "muted" },
          "Click the map to add a point (Shift+click inserts into the nearest leg); drag a point to move it. Point 1 is the start pad, the last point the destination marker: give it the marker's altitude.",
        ),
        h("div", { class: "field" }, h("label", { for: "nd-plan" }, "Import a route (.plan or GeoJSON)"), fileInput),
        h(
          "details",
          {},
          h("summary", {}, "Landing settings"),
          h(
            "div",
            { class: "row" },
            this.visionInput,
            h("label", { for: "nd-vision" }, "Vision landing on the H marker"),
          ),
          h(
            "div",
            { class: "field" },
            h("label", { for: "nd-notfound" }, "If the marker is not found"),
            this.notFoundSel,
          ),
          h(
            "div",
            { class: "field" },
            h("label", { for: "nd-tolerance" }, "Drop tolerance (m from the marker)"),
            this.toleranceInput,
          ),
          h("div", { class: "field" }, h("label", { for: "nd-marker" }, "Marker size (m)"), this.markerSizeInput),
        ),
        this.zoneSlot,
        h("div", { class: "row" }, undoBtn, clearBtn, planBtn),
        h(
          "table",
          { class: "points", "aria-label": "Delivery points" },
          h(
            "thead",
            {},
            h("tr", {}, ...["#", "Latitude", "Longitude", "Alt AMSL (m)", "Leg", ""].map((c) => h("th", {}, c))),
          ),
          this.pointsBody,
        ),
        this.summary,
        this.airspace,
        this.errors,
        this.saveBtn,
      ),
    );
  }

  mounted(): void {
    this.map = createBaseMap(this.mapEl, this.ctx.config);
    this.zoneLayer = new ZoneLayer(this.map);
    this.zonePanel = new ZonePanel(
      this.ctx,
      this.zoneLayer,
      (points) => this.edit(() => points),
      () => this.scheduleCheck(), // an edited or deleted zone changes what the route meets
    );
    setChildren(this.zoneSlot, this.zonePanel.el);
    void this.zonePanel.load().then(() => this.scheduleCheck());
    this.layer.addTo(this.map);
    this.map.on("click", (e: L.LeafletMouseEvent) => this.onMapClick(e));
    this.unsubscribe.push(this.ctx.vehicles.onChange(() => this.fillVehicles()));
    this.fillVehicles();
    void this.loadParcels();
  }

  destroy(): void {
    if (this.checkTimer !== null) clearTimeout(this.checkTimer);
    this.zoneLayer?.destroy();
    for (const u of this.unsubscribe) u();
    this.map?.remove();
  }

  private vehicle(): Vehicle | undefined {
    return this.ctx.vehicles.get(Number(this.vehicleSel.value));
  }

  private parcel(): Parcel | undefined {
    return this.parcels.find((p) => p.id === Number(this.parcelSel.value));
  }

  private async loadParcels(): Promise<void> {
    try {
      const page = await endpoints.parcels(this.ctx.api, { status: "registered", limit: 200 });
      this.parcels = page.items;
      setChildren(
        this.parcelSel,
        h("option", { value: "" }, this.parcels.length ? "Choose a parcel…" : "No registered parcels"),
        ...this.parcels.map((p) =>
          h("option", { value: p.id }, `${p.tracking_code} · ${p.recipient_name} · ${p.weight_kg} kg`),
        ),
      );
      if (this.parcelId !== null) this.parcelSel.value = String(this.parcelId);
    } catch (err) {
      setChildren(this.errors, err instanceof Error ? err.message : String(err));
    }
    this.render();
  }

  private fillVehicles(): void {
    const current = this.vehicleSel.value;
    const usable = this.ctx.vehicles.all().filter((v) => !v.disabled);
    setChildren(
      this.vehicleSel,
      h("option", { value: "" }, usable.length ? "Choose a vehicle…" : "No vehicles registered"),
      ...usable.map((v) => h("option", { value: v.id }, `${v.name} (${v.status})`)),
    );
    if (current) this.vehicleSel.value = current;
    else if (usable.length === 1) {
      this.vehicleSel.value = String(usable[0].id);
      this.onVehicle();
    }
  }

  /** A new vehicle starts the route at its home pad. */
  private onVehicle(): void {
    const v = this.vehicle();
    if (v) {
      if (this.route.length === 0) this.edit(() => [{ ...v.home }]);
      if (!this.altInput.value) this.altInput.value = String(v.home.alt_amsl + DEFAULT_TRANSIT_HEIGHT_M);
      this.map?.setView([v.home.lat, v.home.lon], Math.max(this.map.getZoom(), 17));
    }
    this.render();
  }

  private newAltitude(): number {
    const typed = Number(this.altInput.value);
    if (this.altInput.value !== "" && Number.isFinite(typed)) return typed;
    const start = this.route[0]?.alt_amsl ?? this.vehicle()?.home.alt_amsl ?? 0;
    return start + DEFAULT_TRANSIT_HEIGHT_M;
  }

  private onMapClick(e: L.LeafletMouseEvent): void {
    if (this.zonePanel?.click(e.latlng) || !this.ctx.canAct) return;
    const p: GeoPoint = { lat: e.latlng.lat, lon: e.latlng.lng, alt_amsl: this.newAltitude() };
    const index = e.originalEvent.shiftKey ? insertionIndex(this.route, p.lat, p.lon) : this.route.length;
    this.edit((r) => addPoint(r, p, index, this.limits.maxPoints));
    this.selectedPoint = index;
    this.render();
  }

  private edit(change: (r: Route) => Route): void {
    try {
      const next = change(this.route);
      this.undo.push(this.route);
      if (this.undo.length > 100) this.undo.shift();
      this.route = next;
      this.serverIssues.clear();
      this.violations = []; // they name legs of the old route; the next check redraws them
      if (this.selectedPoint !== null && this.selectedPoint >= next.length) this.selectedPoint = null;
      setChildren(this.errors);
    } catch (err) {
      setChildren(this.errors, err instanceof Error ? err.message : String(err));
    }
    this.render();
  }

  private popUndo(): void {
    const prev = this.undo.pop();
    if (prev) {
      this.route = prev;
      this.selectedPoint = null;
      this.render();
    }
  }

  private async importPlan(fileInput: HTMLInputElement): Promise<void> {
    const file = fileInput.files?.[0];
    if (!file) return;
    try {
      let doc: unknown;
      try {
        doc = JSON.parse(await file.text());
      } catch {
        throw new Error("not a JSON file");
      }
      // The GCS reads both formats (one parser for the API and the UI) and checks the shape.
      const kind = (doc as { fileType?: unknown }).fileType === "Plan" ? "plan" : "geojson";
      const { points } = await endpoints.importRoute(this.ctx.api, kind, doc);
      this.edit(() => points);
      this.map?.fitBounds(L.latLngBounds(points.map((p) => [p.lat, p.lon] as [number, number])).pad(0.3));
    } catch (err) {
      setChildren(this.errors, `${file.name}: ${err instanceof Error ? err.message : String(err)}`);
    }
    fileInput.value = "";
  }

  private render(): void {
    this.drawMap();
    this.drawTable();
    this.drawSummary();
    this.scheduleCheck();
  }

  /** Ask the GCS whether the route meets a zone, once edits pause; the newest answer wins. */
  private scheduleCheck(): void {
    if (this.checkTimer !== null) clearTimeout(this.checkTimer);
    this.checkTimer = setTimeout(() => void this.checkZones(), ZONE_CHECK_DELAY_MS);
  }

  private async checkZones(): Promise<void> {
    const seq = ++this.checkSeq;
    let found: LegViolation[] = [];
    if (this.route.length > 1 && validateRoute(this.route, this.limits).length === 0 && this.zonePanel?.zones.length) {
      try {
        await endpoints.checkRoute(this.ctx.api, [...this.route], this.vehicle()?.id ?? null);
      } catch (err) {
        if (err instanceof ApiError) found = legViolations(err.body);
      }
    }
    if (seq !== this.checkSeq) return;
    this.violations = found;
    this.drawMap();
    setChildren(this.airspace, ...found.map((v) => h("p", { class: "problem" }, v.message)));
  }

  private async planAround(): Promise<void> {
    if (this.route.length < 2) {
      setChildren(this.errors, "place the start and the destination first");
      return;
    }
    try {
      const planned = await endpoints.planRoute(this.ctx.api, {
        start: this.route[0],
        destination: this.route[this.route.length - 1],
        cruise_alt_amsl_m: this.newAltitude(),
        vehicle_id: this.vehicle()?.id ?? null,
      });
      this.edit(() => planned.points);
    } catch (err) {
      setChildren(this.errors, `Plan around: ${err instanceof Error ? err.message : String(err)}`);
    }
  }

  private drawMap(): void {
    if (!this.map) return;
    this.layer.clearLayers();
    const issues = new Set(validateRoute(this.route, this.limits).map((i) => i.index));
    const v = this.vehicle();
    if (v)
      L.marker([v.home.lat, v.home.lon], { icon: homeIcon(), title: `${v.name} home pad`, interactive: false }).addTo(
        this.layer,
      );
    if (this.route.length > 1) {
      L.polyline(
        this.route.map((p) => [p.lat, p.lon] as [number, number]),
        { color: "#1f5fbf", weight: 3, interactive: false },
      ).addTo(this.layer);
    }
    for (const leg of violatingLegs(this.violations, this.route.length)) {
      const ends = [this.route[leg], this.route[leg + 1]].map((p) => [p.lat, p.lon] as [number, number]);
      L.polyline(ends, { color: "#d32f2f", weight: 5, interactive: false, className: "leg-violation" }).addTo(
        this.layer,
      );
    }
    this.route.forEach((p, i) => {
      const extra = `${issues.has(i) ? "invalid" : ""} ${this.selectedPoint === i ? "selected" : ""}`;
      const m = L.marker([p.lat, p.lon], {
        icon: pointIcon(i, pointRole(this.route, i), extra),
        draggable: this.ctx.canAct,
        title: pointTitle(this.route, i),
        alt: pointTitle(this.route, i),
      });
      m.on("dragend", () => {
        const ll = m.getLatLng();
        this.selectedPoint = i;
        this.edit((r) => movePoint(r, i, ll.lat, ll.lng));
      });
      m.on("click", () => {
        this.selectedPoint = i;
        this.render();
        document.getElementById(altitudeFieldId(i))?.focus();
      });
      m.addTo(this.layer);
    });
  }

  private drawTable(): void {
    const problems = new Map<number, string[]>(this.serverIssues);
    for (const i of validateRoute(this.route, this.limits)) {
      if (i.index !== null) problems.set(i.index, [...(problems.get(i.index) ?? []), i.message]);
    }
    drawPointTable(this.pointsBody, {
      route: this.route,
      problems,
      selected: this.selectedPoint,
      editable: this.ctx.canAct,
      edit: (change) => this.edit(change),
    });
  }

  private drawSummary(): void {
    const v = this.vehicle();
    const parcel = this.parcel();
    const issues = validateRoute(this.route, this.limits);
    const routeWide = issues.filter((i) => i.index === null).map((i) => i.message);
    if (!v) {
      setChildren(this.summary, h("p", { class: "muted" }, "Choose a vehicle to see the estimate."));
      this.saveBtn.disabled = true;
      return;
    }
    const battery = this.ctx.store.vehicles.get(v.id)?.telemetry?.battery_pct ?? null;
    const { estimate: e, nodes } = estimateView(this.route, v, parcel, battery, this.ctx.config.landing_allowance_s);
    setChildren(this.summary, ...nodes, ...routeWide.map((m) => h("p", { class: "problem" }, m)));
    this.saveBtn.disabled = !this.ctx.canAct || !parcel || issues.length > 0 || e.problems.length > 0;
  }

  private async save(): Promise<void> {
    const v = this.vehicle();
    const parcel = this.parcel();
    if (!v || !parcel) return;
    this.saveBtn.disabled = true;
    try {
      const d = await endpoints.createDelivery(this.ctx.api, {
        parcel_id: parcel.id,
        vehicle_id: v.id,
        points: [...this.route],
        landing: {
          use_vision: this.visionInput.checked,
          on_marker_not_found: this.notFoundSel.value as "position_land" | "search",
          drop_tolerance_m: Number(this.toleranceInput.value),
          marker_size_m: Number(this.markerSizeInput.value),
        },
      });
      this.ctx.navigate(`#/deliveries/${d.id}`);
    } catch (err) {
      if (err instanceof ApiError) {
        // Errors of one delivery point go to its row; the rest above the save button.
        const lines = [...err.errors.form];
        for (const [path, messages] of Object.entries(err.errors.fields)) {
          const m = /^points\.(\d+)/.exec(path);
          if (m && Number(m[1]) < this.route.length) this.serverIssues.set(Number(m[1]), messages);
          else lines.push(`${path}: ${messages.join("; ")}`);
        }
        setChildren(this.errors, ...lines.map((l) => h("div", {}, l)));
        this.drawTable();
      } else setChildren(this.errors, String(err));
      this.saveBtn.disabled = false;
    }
  }
}
