/**
 * The dispatch screen's logic: the queue's figures as operators read them, a proposal
 * joined with the queue it was made from, its explanations split for display, the
 * parcels left over grouped by reason, and the apply request for what was shown.
 * Pure, so it is tested alone.
 */

import type { Assignment, DispatchPlan, QueuedParcel } from "../api/types";
import type { ApplyRequest, PadCreate } from "../generated/contracts";
import { fmtDistance, fmtDuration, fmtNumber } from "./format";

/** How long a parcel has waited: "just now", "12 min", "3 h 05 min", "2 d 4 h". */
export function fmtAge(createdIso: string, nowMs: number): string {
  const created = Date.parse(createdIso);
  if (Number.isNaN(created)) return "—";
  const min = Math.floor(Math.max(0, nowMs - created) / 60_000);
  if (min < 1) return "just now";
  if (min < 60) return `${min} min`;
  const hours = Math.floor(min / 60);
  if (hours < 24) return `${hours} h ${String(min % 60).padStart(2, "0")} min`;
  return `${Math.floor(hours / 24)} d ${hours % 24} h`;
}

/** Priority with its sign: the queue takes higher first, 0 is the default. */
export function fmtPriority(priority: number): string {
  return priority > 0 ? `+${priority}` : String(priority);
}

export interface Explanation {
  /** Why this vehicle, e.g. "nearest free vehicle of 3 able". */
  headline: string;
  /** The figures behind it, e.g. "100 m from its home pad to Clinic roof". */
  details: string[];
}

/**
 * The planner's `why` ("NAME: HEADLINE (FACT; FACT; …)") without the vehicle's name,
 * which the row shows already. Any other wording is shown whole, never lost.
 */
export function explain(a: Pick<Assignment, "why" | "vehicle_name">): Explanation {
  const prefix = `${a.vehicle_name}: `;
  const text = a.why.startsWith(prefix) ? a.why.slice(prefix.length) : a.why;
  const m = /^([^(]+?)\s*\((.+)\)$/.exec(text);
  if (!m) return { headline: text, details: [] };
  return {
    headline: m[1],
    details: m[2]
      .split(";")
      .map((d) => d.trim())
      .filter(Boolean),
  };
}

/** One line for a proposed route: "310 m at 102 m AMSL · round trip 2:18 of 16:48 usable". */
export function routeSummary(a: Pick<Assignment, "points" | "distance_m" | "round_trip_s" | "usable_s">): string {
  // dp_2 is the cruise point over the home pad (the planner's route: up, across, down).
  const cruise = a.points.length > 2 ? ` at ${fmtNumber(a.points[1].alt_amsl, 0, "m")} AMSL` : "";
  return (
    `${fmtDistance(a.distance_m)}${cruise} · ` +
    `round trip ${fmtDuration(a.round_trip_s)} of ${fmtDuration(a.usable_s)} usable`
  );
}

/** What the screen knows of a parcel in a proposal, from the queue the plan was made from. */
export interface ParcelFacts {
  id: number;
  trackingCode: string;
  weightKg: number | null;
  padName: string;
}

/** What a parcel is and where it goes: "1.5 kg → Clinic roof". */
export function parcelLoad(p: ParcelFacts): string {
  return `${p.weightKg ?? "—"} kg → ${p.padName}`;
}

export interface PlacedRow {
  parcel: ParcelFacts;
  assignment: Assignment;
}

export interface UnplacedGroup {
  why: string;
  parcels: ParcelFacts[];
}

export interface PlanView {
  placed: PlacedRow[];
  /** One group per reason, in the order the planner gave them (queue order). */
  unplaced: UnplacedGroup[];
  /** How many parcels are not placed, all reasons together. */
  unplacedCount: number;
}

/** A proposal with each parcel's weight and pad; a parcel gone from the queue keeps its code. */
export function planView(plan: DispatchPlan, queue: readonly QueuedParcel[]): PlanView {
  const byId = new Map(queue.map((q) => [q.parcel.id, q]));
  const facts = (id: number, code: string): ParcelFacts => {
    const q = byId.get(id);
    return { id, trackingCode: code, weightKg: q?.parcel.weight_kg ?? null, padName: q?.pad.name ?? "—" };
  };
  const groups = new Map<string, UnplacedGroup>();
  for (const u of plan.unplaced) {
    let group = groups.get(u.why);
    if (!group) {
      group = { why: u.why, parcels: [] };
      groups.set(u.why, group);
    }
    group.parcels.push(facts(u.parcel_id, u.tracking_code));
  }
  return {
    placed: plan.assignments.map((a) => ({ parcel: facts(a.parcel_id, a.tracking_code), assignment: a })),
    unplaced: [...groups.values()],
    unplacedCount: plan.unplaced.length,
  };
}

/**
 * The apply request for the proposal as shown: its (parcel, vehicle) pairs in its order,
 * less those the operator left out. Null when nothing is left to apply.
 */
export function applyRequest(plan: DispatchPlan, leftOut: ReadonlySet<number>): ApplyRequest | null {
  const pairs = plan.assignments
    .filter((a) => !leftOut.has(a.parcel_id))
    .map((a) => ({ parcel_id: a.parcel_id, vehicle_id: a.vehicle_id }));
  const [first, ...rest] = pairs;
  return first ? { assignments: [first, ...rest] } : null;
}

/** Each created delivery with what it carries on which vehicle: `delivery_ids` follow the request's order. */
export function createdDeliveries(
  ids: readonly number[],
  sent: ApplyRequest,
  plan: DispatchPlan,
): { id: number; what: string }[] {
  const byParcel = new Map(plan.assignments.map((a) => [a.parcel_id, a]));
  return ids.map((id, i) => {
    const a = byParcel.get(sent.assignments[i]?.parcel_id ?? -1);
    return { id, what: a ? `${a.tracking_code} on ${a.vehicle_name}` : "" };
  });
}

/**
 * The pad form's text fields as the API takes them. An empty or unreadable number goes as
 * null, so that the API's answer names the field (the form shows it there).
 */
export function padCreate(value: (field: string) => string, hasMarker: boolean): PadCreate {
  const n = (field: string) => {
    const raw = value(field).trim();
    const x = Number(raw);
    return (raw === "" || !Number.isFinite(x) ? null : x) as number;
  };
  return {
    name: value("name").trim(),
    position: { lat: n("position.lat"), lon: n("position.lon"), alt_amsl: n("position.alt_amsl") },
    has_marker: hasMarker,
  };
}

/** "2 deliveries" / "1 delivery": the Apply button says what it creates. */
export function countOf(n: number, one: string, many: string): string {
  return `${n} ${n === 1 ? one : many}`;
}
