/**
 * Vehicles on a Leaflet map: an arrow turned to the heading and coloured by agent
 * state, greyed when stale, with its trail and, during landing, the agent's current
 * estimate of the marker position. One vehicle may be highlighted (the one in focus).
 */

import L from "leaflet";
import { isLandingPhase, stateGroup } from "../lib/stateStyle";
import type { LiveStore, VehicleLive } from "../live/store";

interface Drawn {
  marker: L.Marker;
  arrow: SVGElement | null;
  label: HTMLElement | null;
  trail: L.Polyline;
  /** VehicleLive.trailAdded when the trail was last drawn, and points on the polyline. */
  trailSeen: number;
  trailDrawn: number;
  estimate: L.Marker | null;
  classes: string;
  rotation: number;
}

/**
 * Leaflet restacks a marker by its screen y on every move (a z-index write that makes
 * Chromium re-sort every composited marker layer); vehicles keep one fixed stacking.
 */
class VehicleMarker extends L.Marker {
  _updateZIndex(): void {
    const icon = this.getElement();
    if (icon && !icon.style.zIndex) icon.style.zIndex = "100000"; // above route and home markers
  }
}

const ARROW = '<svg viewBox="-15 -15 30 30" aria-hidden="true"><path d="M0,-13 L9,11 L0,6 L-9,11 Z"/></svg>';

/** Trails are redrawn together at this period: a repaint of every path per message is what costs. */
const TRAIL_PERIOD_MS = 1000;

export class VehicleLayer {
  private readonly drawn = new Map<number, Drawn>();
  private readonly group = L.layerGroup();
  private readonly trailsDue = new Set<number>();
  private readonly trailTimer: ReturnType<typeof setInterval>;
  private focused: number | null = null;

  constructor(
    map: L.Map,
    private readonly store: LiveStore,
    private readonly nameOf: (id: number) => string,
    private readonly onSelect: (id: number) => void,
    /** Only these vehicles (null: all). */
    private readonly only: ReadonlySet<number> | null = null,
  ) {
    this.group.addTo(map);
    this.trailTimer = setInterval(() => this.drawTrails(), TRAIL_PERIOD_MS);
  }

  /** Redraw the given vehicles from the store. */
  update(ids: Iterable<number>): void {
    for (const id of ids) {
      if (this.only && !this.only.has(id)) continue;
      const v = this.store.vehicles.get(id);
      if (v) this.draw(v);
    }
  }

  updateAll(): void {
    this.update(this.store.vehicles.keys());
  }

  /** Highlight this vehicle (null: none). */
  setFocused(id: number | null): void {
    const before = this.focused;
    this.focused = id;
    this.update([before, id].filter((v): v is number => v !== null));
  }

  position(id: number): L.LatLng | null {
    return this.drawn.get(id)?.marker.getLatLng() ?? null;
  }

  /** Bounds of every drawn vehicle, or null when none has a position. */
  bounds(): L.LatLngBounds | null {
    const pts = [...this.drawn.values()].map((d) => d.marker.getLatLng());
    return pts.length ? L.latLngBounds(pts) : null;
  }

  destroy(): void {
    clearInterval(this.trailTimer);
    this.group.remove();
    this.drawn.clear();
  }

  private draw(v: VehicleLive): void {
    const t = v.telemetry;
    if (!t || t.lat_deg == null || t.lon_deg == null) return;
    const pos = L.latLng(t.lat_deg, t.lon_deg);
    let d = this.drawn.get(v.id);
    if (!d) {
      const name = this.nameOf(v.id);
      const marker = new VehicleMarker(pos, {
        icon: L.divIcon({
          className: "veh-icon",
          html: `${ARROW}<span class="label"></span>`,
          iconSize: [30, 30],
          iconAnchor: [15, 15],
        }),
        keyboard: true,
        title: name,
        alt: `Vehicle ${name}`,
      });
      marker.on("click", () => this.onSelect(v.id));
      const trail = L.polyline([], { color: "#1f5fbf", weight: 2, opacity: 0.6, interactive: false });
      trail.addTo(this.group);
      marker.addTo(this.group);
      const el = marker.getElement() ?? null;
      d = {
        marker,
        arrow: el?.querySelector("svg") ?? null,
        label: el?.querySelector<HTMLElement>(".label") ?? null,
        trail,
        trailSeen: 0,
        trailDrawn: 0,
        estimate: null,
        classes: "",
        rotation: Number.NaN,
      };
      if (d.label) d.label.textContent = name;
      this.drawn.set(v.id, d);
    } else {
      d.marker.setLatLng(pos);
    }
    const stale = this.store.isStale(v);
    const focused = v.id === this.focused ? " focused" : "";
    const classes = `veh-icon s-${stateGroup(t.state)}${stale ? " stale" : ""}${focused}`;
    const el = d.marker.getElement();
    if (el && classes !== d.classes) {
      el.className = `${classes} leaflet-marker-icon leaflet-interactive`;
      d.classes = classes;
    }
    const heading = t.heading_rad ?? t.yaw_rad;
    const deg = heading == null ? 0 : (heading * 180) / Math.PI;
    if (d.arrow && deg !== d.rotation) {
      d.arrow.style.transform = `rotate(${deg.toFixed(1)}deg)`;
      d.rotation = deg;
    }
    if (d.trailSeen === 0) this.drawTrail(d, v);
    else this.trailsDue.add(v.id);
    this.drawEstimate(d, v);
  }

  private drawTrails(): void {
    for (const id of this.trailsDue) {
      const d = this.drawn.get(id);
      const v = this.store.vehicles.get(id);
      if (d && v) this.drawTrail(d, v);
    }
    this.trailsDue.clear();
  }

  private drawTrail(d: Drawn, v: VehicleLive): void {
    // Append the new points; rebuild from the store's bounded trail only once the
    // polyline has grown half again past it, so a long flight costs O(1) per update.
    const fresh = v.trailAdded - d.trailSeen;
    if (fresh === 0) return;
    if (d.trailDrawn > 0 && fresh <= v.trail.length && d.trailDrawn + fresh <= 1.5 * Math.max(v.trail.length, 100)) {
      for (const p of v.trail.slice(v.trail.length - fresh)) d.trail.addLatLng(p);
      d.trailDrawn += fresh;
    } else {
      d.trail.setLatLngs(v.trail);
      d.trailDrawn = v.trail.length;
    }
    d.trailSeen = v.trailAdded;
  }

  private drawEstimate(d: Drawn, v: VehicleLive): void {
    const est = v.telemetry?.marker_estimate;
    if (est && isLandingPhase(v.telemetry?.state)) {
      const pos = L.latLng(est.lat, est.lon);
      if (!d.estimate) {
        d.estimate = L.marker(pos, {
          icon: L.divIcon({ className: "est-icon", html: "⌖", iconSize: [24, 24], iconAnchor: [12, 12] }),
          title: `Estimated marker position (${this.nameOf(v.id)})`,
          alt: "Estimated marker position",
          interactive: false,
        }).addTo(this.group);
      } else d.estimate.setLatLng(pos);
    } else if (d.estimate) {
      d.estimate.remove();
      d.estimate = null;
    }
  }
}
