/**
 * One vehicle's card in the side panel: what an operator watches, updated in place
 * (text only changes when the value does), greyed when telemetry is stale, link
 * problems in red.
 */

import type { GeoPoint } from "../generated/contracts";
import {
  DASH,
  fmtAltitude,
  fmtDistance,
  fmtHeading,
  fmtNumber,
  fmtPercent,
  fmtSpeed,
  fmtVolts,
  humanize,
} from "../lib/format";
import { distanceM } from "../lib/geo";
import { stateGroup } from "../lib/stateStyle";
import type { LiveStore, VehicleLive } from "../live/store";
import { h, setText, toggleClass } from "./dom";

const FIELDS = [
  ["mode", "Flight mode"],
  ["agent", "Agent state"],
  ["armed", "Armed"],
  ["inair", "In air"],
  ["amsl", "Alt AMSL"],
  ["agl", "Above ground"],
  ["gs", "Ground speed"],
  ["vs", "Vertical speed"],
  ["hdg", "Heading"],
  ["gps", "GPS"],
  ["batt", "Battery"],
  ["volt", "Voltage"],
  ["dest", "To destination"],
  ["home", "To home"],
  ["gcs", "GCS link"],
  ["ap", "Autopilot link"],
] as const;

type FieldKey = (typeof FIELDS)[number][0];

export interface PanelContext {
  destination: GeoPoint | null;
  home: GeoPoint | null;
}

function yesNo(v: boolean | null | undefined): string {
  return v == null ? DASH : v ? "yes" : "no";
}

export class VehiclePanel {
  readonly el: HTMLElement;
  private readonly values = new Map<FieldKey, HTMLElement>();
  private readonly dot = h("span", { class: "dot" });
  private readonly status = h("span", { class: "badge" });
  private readonly extra = h("div", { class: "muted" });
  private readonly nameEl = h("span", { class: "name" });

  constructor(
    readonly vehicleId: number,
    name: string,
    private readonly store: LiveStore,
    onSelect: (id: number) => void,
  ) {
    const dl = h("dl", {});
    for (const [key, label] of FIELDS) {
      const dd = h("dd", { "data-field": key });
      this.values.set(key, dd);
      dl.append(h("dt", {}, label), dd);
    }
    this.el = h(
      "article",
      { class: "vcard", "data-vehicle": vehicleId, tabindex: 0 },
      h("header", {}, this.dot, this.nameEl, this.status),
      dl,
      this.extra,
    );
    this.setName(name);
    this.el.addEventListener("click", () => onSelect(vehicleId));
    this.el.addEventListener("keydown", (e) => {
      if (e.key === "Enter") onSelect(vehicleId);
    });
  }

  setName(name: string): void {
    setText(this.nameEl, name);
    this.el.setAttribute("aria-label", `Vehicle ${name}`);
  }

  setSelected(on: boolean): void {
    toggleClass(this.el, "selected", on);
  }

  update(v: VehicleLive, ctx: PanelContext): void {
    const t = v.telemetry;
    const p = v.presence;
    const stale = this.store.isStale(v);
    toggleClass(this.el, "stale", stale);
    this.dot.className = `dot s-${stateGroup(t?.state ?? p?.agent_state)}`;
    const status = p?.status ?? (t ? "online" : "offline");
    setText(this.status, stale && status === "online" ? "stale" : status);
    this.status.className = `badge ${stale && status === "online" ? "stale" : status}`;

    const set = (key: FieldKey, text: string, alert = false) => {
      const el = this.values.get(key)!;
      setText(el, text);
      toggleClass(el, "alert", alert);
    };
    set("mode", t?.flight_mode ?? DASH);
    set("agent", humanize(t?.state ?? p?.agent_state));
    set("armed", yesNo(t?.armed));
    set("inair", yesNo(t?.in_air));
    set("amsl", fmtAltitude(t?.alt_amsl_m));
    // Range finder when in range (roof or ground below), else height above home.
    set(
      "agl",
      t?.range_m != null
        ? `${fmtAltitude(t.range_m)} (range)`
        : t?.alt_rel_m != null
          ? `${fmtAltitude(t.alt_rel_m)} (home)`
          : DASH,
    );
    const gs = t?.vel_n_m_s != null && t?.vel_e_m_s != null ? Math.hypot(t.vel_n_m_s, t.vel_e_m_s) : null;
    set("gs", fmtSpeed(gs));
    set(
      "vs",
      t?.vel_d_m_s != null
        ? `${fmtSpeed(-t.vel_d_m_s)} ${-t.vel_d_m_s > 0.05 ? "↑" : -t.vel_d_m_s < -0.05 ? "↓" : ""}`.trim()
        : DASH,
    );
    set("hdg", fmtHeading(t?.heading_rad ?? t?.yaw_rad));
    const fix = t?.gps_fix;
    set("gps", fix ? `${fix.toUpperCase()} · ${t?.gps_satellites ?? DASH} sats` : DASH, fix === "none" || fix === "2d");
    const batt = t?.battery_pct;
    set("batt", fmtPercent(batt), batt != null && batt < 25);
    set("volt", fmtVolts(t?.battery_v));
    const here = t?.lat_deg != null && t?.lon_deg != null ? { lat: t.lat_deg, lon: t.lon_deg } : null;
    set("dest", here && ctx.destination ? fmtDistance(distanceM(here, ctx.destination)) : DASH);
    set("home", here && ctx.home ? fmtDistance(distanceM(here, ctx.home)) : DASH);

    const link = p?.link;
    const gcsUp = link ? link.connected && status !== "offline" : t !== null && !stale;
    const gcsText = !gcsUp
      ? "LOST"
      : `${link?.latency_ms != null ? fmtNumber(link.latency_ms, 0, "ms") : t?.gcs_link_latency_ms != null ? fmtNumber(t.gcs_link_latency_ms, 0, "ms") : DASH} · loss ${link?.loss_pct != null ? fmtPercent(link.loss_pct) : DASH}`;
    set("gcs", gcsText, !gcsUp || (link?.loss_pct ?? 0) > 10);
    const ap = t?.autopilot_connected ?? link?.autopilot_connected ?? null;
    set("ap", ap == null ? DASH : ap ? "connected" : "LOST", ap === false);
    const deliveryId = t?.delivery_id ?? p?.delivery_id ?? null;
    setText(this.extra, deliveryId ? `Delivery #${deliveryId}` : "No active delivery");
  }
}
