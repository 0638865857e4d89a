/**
 * The fleet screen's rows: each vehicle of `GET /api/fleet` merged with what the live
 * stream knows newer (link, battery), then filtered and sorted. Pure, so it is tested alone.
 */

import {
  type CurrentDelivery,
  type DeliveryStatus,
  type FleetVehicle,
  type OpsStatus,
  OpsStatusValues,
  type VehicleStatus,
} from "../generated/contracts";
import type { VehicleLive } from "../live/store";

export interface FleetRow {
  id: number;
  name: string;
  link: VehicleStatus;
  /** GCS link round trip, ms, while the link is up. */
  latencyMs: number | null;
  ops: OpsStatus;
  /** Why it is in maintenance; empty otherwise. */
  opsReason: string;
  disabled: boolean;
  battery: number | null;
  deliveryId: number | null;
  deliveryStatus: DeliveryStatus | null;
  /** Share of the estimated flight time flown, 0..1; null without a started delivery. */
  progress: number | null;
}

/** What the live stream says of a vehicle, newer than the fleet list when present. */
export interface LiveFacts {
  link: VehicleStatus | null;
  latencyMs: number | null;
  battery: number | null;
}

export type FleetSortKey = "name" | "link" | "ops" | "battery" | "delivery" | "progress";
export type SortDir = "asc" | "desc";

export interface FleetSort {
  key: FleetSortKey;
  dir: SortDir;
}

export interface FleetFilter {
  /** Part of the vehicle's name, any case; empty: every vehicle. */
  text: string;
  /** One operational status; empty: any. */
  ops: OpsStatus | "";
}

export const DEFAULT_SORT: FleetSort = { key: "name", dir: "asc" };

const LINK_ORDER: Record<VehicleStatus, number> = { online: 0, stale: 1, offline: 2 };
const OPS_ORDER = new Map<OpsStatus, number>(OpsStatusValues.map((s, i) => [s, i]));

/** The server's progress (time since the start over the estimate), at `nowMs` instead of when it answered. */
export function progressAt(d: CurrentDelivery, nowMs: number): number {
  if (!d.started_at || d.estimated_flight_time_s <= 0) return d.progress;
  const started = Date.parse(d.started_at);
  if (Number.isNaN(started)) return d.progress;
  const p = (nowMs - started) / 1000 / d.estimated_flight_time_s;
  return Math.max(0, Math.min(1, p));
}

/** The live facts of a vehicle: its presence's link (stale once telemetry stops), latency and battery. */
export function liveFacts(v: VehicleLive, stale: boolean): LiveFacts {
  const t = v.telemetry;
  const p = v.presence;
  const status = p?.status ?? (t ? "online" : null);
  const link = status === "online" && stale ? "stale" : status;
  const latencyMs = link === "online" ? (p?.link.latency_ms ?? t?.gcs_link_latency_ms ?? null) : null;
  return { link, latencyMs, battery: t?.battery_pct ?? null };
}

export function fleetRow(entry: FleetVehicle, live: LiveFacts | null, nowMs: number): FleetRow {
  const v = entry.vehicle;
  const d = entry.delivery;
  return {
    id: v.id,
    name: v.name,
    link: live?.link ?? v.status,
    latencyMs: live?.latencyMs ?? null,
    ops: v.ops_status,
    opsReason: v.ops_reason,
    disabled: v.disabled,
    battery: live?.battery ?? v.battery_pct,
    deliveryId: d?.id ?? null,
    deliveryStatus: d?.status ?? null,
    progress: d?.started_at ? progressAt(d, nowMs) : null,
  };
}

export function matches(row: FleetRow, filter: FleetFilter): boolean {
  if (filter.ops && row.ops !== filter.ops) return false;
  const text = filter.text.trim().toLowerCase();
  return !text || row.name.toLowerCase().includes(text);
}

/** The sort value of a row; null sorts last in either direction. */
function value(row: FleetRow, key: FleetSortKey): number | string | null {
  switch (key) {
    case "name":
      return row.name;
    case "link":
      return LINK_ORDER[row.link];
    case "ops":
      return OPS_ORDER.get(row.ops) ?? OPS_ORDER.size;
    case "battery":
      return row.battery;
    case "delivery":
      return row.deliveryId;
    case "progress":
      return row.progress;
  }
}

function compareValues(a: number | string, b: number | string): number {
  if (typeof a === "number" && typeof b === "number") return a - b;
  return String(a).localeCompare(String(b), undefined, { numeric: true, sensitivity: "base" });
}

export function compareRows(a: FleetRow, b: FleetRow, sort: FleetSort): number {
  const va = value(a, sort.key);
  const vb = value(b, sort.key);
  if (va !== null && vb !== null) {
    const c = compareValues(va, vb);
    if (c !== 0) return sort.dir === "asc" ? c : -c;
  } else if (va !== vb) {
    return va === null ? 1 : -1;
  }
  // Ties (and equal missing values) by name, then id, always ascending: a stable order.
  return compareValues(a.name, b.name) || a.id - b.id;
}

/** The rows to show: those matching the filter, in the sort's order. */
export function visibleRows(rows: readonly FleetRow[], filter: FleetFilter, sort: FleetSort): FleetRow[] {
  return rows.filter((r) => matches(r, filter)).sort((a, b) => compareRows(a, b, sort));
}

/** A click on a column header: the same column flips its direction, another starts ascending. */
export function nextSort(current: FleetSort, key: FleetSortKey): FleetSort {
  if (current.key === key) return { key, dir: current.dir === "asc" ? "desc" : "asc" };
  return { key, dir: "asc" };
}
