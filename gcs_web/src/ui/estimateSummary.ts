/** The pre-flight estimate of the route editor, against the chosen vehicle's limits. */

import type { Parcel, UiConfig, Vehicle } from "../api/types";
import { type Estimate, estimateDelivery, type FlightEnvelope } from "../lib/estimate";
import { fmtDistance, fmtDuration, fmtNumber, fmtPercent } from "../lib/format";
import type { Route, RouteLimits } from "../lib/route";
import { h } from "./dom";

export function routeLimits(config: UiConfig): RouteLimits {
  return {
    altAmslMinM: config.alt_amsl_min_m,
    altAmslMaxM: config.alt_amsl_max_m,
    maxHeightAboveStartM: config.max_height_above_start_m,
    minPointSpacingM: config.min_point_spacing_m,
    maxPoints: config.max_route_points,
  };
}

export function envelopeOf(v: Vehicle, landingAllowanceS: number): FlightEnvelope {
  return {
    flightTimeS: v.flight_time_s,
    cruiseSpeedMS: v.cruise_speed_m_s,
    climbSpeedMS: v.climb_speed_m_s,
    descentSpeedMS: v.descent_speed_m_s,
    batteryReservePct: v.battery_reserve_pct,
    maxPayloadKg: v.max_payload_kg,
    landingAllowanceS,
  };
}

/** The estimate and what to show of it; `problems` block the save. */
export function estimateView(
  route: Route,
  v: Vehicle,
  parcel: Parcel | undefined,
  batteryPct: number | null,
  landingAllowanceS: number,
): { estimate: Estimate; nodes: HTMLElement[] } {
  const e = estimateDelivery(route, envelopeOf(v, landingAllowanceS), batteryPct, parcel?.weight_kg ?? null);
  const row = (label: string, value: string, key?: string) => [
    h("dt", {}, label),
    h("dd", { "data-estimate": key }, value),
  ];
  const nodes = [
    h("h3", {}, "Estimate"),
    h(
      "dl",
      { class: "summary" },
      ...row("Distance (one way)", fmtDistance(e.lengthM), "distance"),
      ...row("Outbound / return", `${fmtDuration(e.outboundS)} / ${fmtDuration(e.returnS)}`),
      ...row("Flight time (round trip)", fmtDuration(e.roundTripS), "time"),
      ...row("Usable flight time", `${fmtDuration(e.usableS)} (reserve ${fmtNumber(v.battery_reserve_pct, 0, "%")})`),
      ...row("Battery used", fmtPercent(e.batteryUsedPct), "battery"),
      ...row(
        "Battery on return",
        e.batteryAtEndPct === null ? "unknown (no live battery)" : fmtPercent(e.batteryAtEndPct),
      ),
      ...row("Payload", parcel ? `${parcel.weight_kg} kg of ${v.max_payload_kg} kg` : "—"),
    ),
    ...e.problems.map((m) => h("p", { class: "problem" }, m)),
    ...e.warnings.map((m) => h("p", { class: "warning" }, m)),
  ];
  return { estimate: e, nodes };
}
