import { describe, expect, it } from "vitest";
import type { FleetVehicle, VehicleOut } from "../src/generated/contracts";
import {
  compareRows,
  DEFAULT_SORT,
  type FleetRow,
  fleetRow,
  liveFacts,
  matches,
  nextSort,
  progressAt,
  visibleRows,
} from "../src/lib/fleet";
import type { VehicleLive } from "../src/live/store";

function row(over: Partial<FleetRow> & { id: number; name: string }): FleetRow {
  return {
    link: "online",
    latencyMs: null,
    ops: "available",
    opsReason: "",
    disabled: false,
    battery: null,
    deliveryId: null,
    deliveryStatus: null,
    progress: null,
    ...over,
  };
}

const ROWS: FleetRow[] = [
  row({ id: 1, name: "hexa-10", battery: 80, link: "offline", ops: "maintenance", opsReason: "motor 3" }),
  row({ id: 2, name: "hexa-2", battery: 35, ops: "in_flight", deliveryId: 7, progress: 0.4 }),
  row({ id: 3, name: "Alpine", battery: null, link: "stale", ops: "turnaround" }),
  row({ id: 4, name: "hexa-1", battery: 35, deliveryId: 9, deliveryStatus: "planned" }),
];

const ids = (rows: FleetRow[]) => rows.map((r) => r.id);

function vehicle(over: Partial<VehicleOut> = {}): VehicleOut {
  return {
    agent_version: null,
    battery_pct: 61,
    battery_reserve_pct: 20,
    climb_speed_m_s: 2,
    created_at: "2025-01-01T00:00:00Z",
    cruise_speed_m_s: 8,
    descent_speed_m_s: 1,
    description: "",
    disabled: false,
    flight_time_s: 1500,
    home: { lat: 36.38, lon: 127.36, alt_amsl: 72 },
    id: 5,
    last_seen_at: null,
    max_payload_kg: 3,
    name: "hexa-5",
    ops_changed_at: "2025-01-01T00:00:00Z",
    ops_reason: "",
    ops_status: "in_flight",
    status: "offline",
    ...over,
  };
}

function live(over: Partial<VehicleLive> = {}): VehicleLive {
  return { id: 5, presence: null, telemetry: null, telemetryAt: null, trail: [], trailAdded: 0, ...over };
}

describe("fleet sorting", () => {
  it("sorts by name by default, numbers in names by value, case aside", () => {
    expect(ids(visibleRows(ROWS, { text: "", ops: "" }, DEFAULT_SORT))).toEqual([3, 4, 2, 1]);
  });

  it("sorts descending too, with ties by name ascending and missing values last either way", () => {
    const asc = visibleRows(ROWS, { text: "", ops: "" }, { key: "battery", dir: "asc" });
    expect(ids(asc)).toEqual([4, 2, 1, 3]);
    const desc = visibleRows(ROWS, { text: "", ops: "" }, { key: "battery", dir: "desc" });
    expect(ids(desc)).toEqual([1, 4, 2, 3]);
  });

  it("orders link and operational status by their meaning, not their spelling", () => {
    expect(ids(visibleRows(ROWS, { text: "", ops: "" }, { key: "link", dir: "asc" }))).toEqual([4, 2, 3, 1]);
    expect(ids(visibleRows(ROWS, { text: "", ops: "" }, { key: "ops", dir: "asc" }))).toEqual([4, 2, 3, 1]);
    expect(ids(visibleRows(ROWS, { text: "", ops: "" }, { key: "ops", dir: "desc" }))).toEqual([1, 3, 2, 4]);
  });

  it("sorts by delivery and progress, vehicles without one last", () => {
    expect(ids(visibleRows(ROWS, { text: "", ops: "" }, { key: "delivery", dir: "desc" }))).toEqual([4, 2, 3, 1]);
    expect(ids(visibleRows(ROWS, { text: "", ops: "" }, { key: "progress", dir: "asc" }))).toEqual([2, 3, 4, 1]);
  });

  it("is a total order: equal rows compare by id", () => {
    const a = row({ id: 1, name: "same" });
    const b = row({ id: 2, name: "same" });
    expect(compareRows(a, b, { key: "battery", dir: "desc" })).toBeLessThan(0);
    expect(compareRows(b, a, { key: "battery", dir: "desc" })).toBeGreaterThan(0);
  });

  it("a header click flips the same column and starts another ascending", () => {
    expect(nextSort(DEFAULT_SORT, "name")).toEqual({ key: "name", dir: "desc" });
    expect(nextSort({ key: "name", dir: "desc" }, "name")).toEqual({ key: "name", dir: "asc" });
    expect(nextSort({ key: "name", dir: "desc" }, "battery")).toEqual({ key: "battery", dir: "asc" });
  });

  it("does not reorder the caller's rows", () => {
    const copy = [...ROWS];
    visibleRows(ROWS, { text: "", ops: "" }, { key: "battery", dir: "asc" });
    expect(ROWS).toEqual(copy);
  });
});

describe("fleet filtering", () => {
  it("matches part of the name in any case, ignoring surrounding spaces", () => {
    expect(ids(visibleRows(ROWS, { text: "  HEXA-1 ", ops: "" }, DEFAULT_SORT))).toEqual([4, 1]);
    expect(matches(ROWS[2]!, { text: "pin", ops: "" })).toBe(true);
    expect(matches(ROWS[2]!, { text: "hexa", ops: "" })).toBe(false);
  });

  it("keeps one operational status, and combines with the text", () => {
    expect(ids(visibleRows(ROWS, { text: "", ops: "maintenance" }, DEFAULT_SORT))).toEqual([1]);
    expect(ids(visibleRows(ROWS, { text: "alp", ops: "maintenance" }, DEFAULT_SORT))).toEqual([]);
    expect(ids(visibleRows(ROWS, { text: "hexa", ops: "available" }, DEFAULT_SORT))).toEqual([4]);
  });
});

describe("fleet rows", () => {
  const started = "2025-01-01T12:00:00Z";
  const delivery = {
    id: 11,
    status: "in_flight" as const,
    agent_state: "enroute" as const,
    started_at: started,
    estimated_flight_time_s: 200,
    progress: 0.1,
  };

  it("takes the progress at the time shown, clamped to 0..1", () => {
    const t0 = Date.parse(started);
    expect(progressAt(delivery, t0 + 50_000)).toBeCloseTo(0.25);
    expect(progressAt(delivery, t0 + 500_000)).toBe(1);
    expect(progressAt(delivery, t0 - 5_000)).toBe(0);
    expect(progressAt({ ...delivery, started_at: null, progress: 0 }, t0)).toBe(0);
  });

  it("uses the fleet list alone without live data, progress only once started", () => {
    const entry: FleetVehicle = { vehicle: vehicle(), delivery: { ...delivery, started_at: null, progress: 0 } };
    expect(fleetRow(entry, null, 0)).toEqual({
      id: 5,
      name: "hexa-5",
      link: "offline",
      latencyMs: null,
      ops: "in_flight",
      opsReason: "",
      disabled: false,
      battery: 61,
      deliveryId: 11,
      deliveryStatus: "in_flight",
      progress: null,
    });
    expect(fleetRow({ vehicle: vehicle(), delivery: null }, null, 0).deliveryId).toBeNull();
  });

  it("prefers the live link and battery, and keeps the list's where the stream has none", () => {
    const entry: FleetVehicle = { vehicle: vehicle(), delivery };
    const now = Date.parse(started) + 100_000;
    const r = fleetRow(entry, { link: "online", latencyMs: 12, battery: 88 }, now);
    expect([r.link, r.latencyMs, r.battery, r.progress]).toEqual(["online", 12, 88, 0.5]);
    expect(fleetRow(entry, { link: null, latencyMs: null, battery: null }, now).battery).toBe(61);
  });

  it("reads live facts from the stream: a quiet online vehicle is stale, latency only while up", () => {
    const presence = {
      type: "presence" as const,
      vehicle_id: 5,
      status: "online" as const,
      link: { connected: true, latency_ms: 9, window_s: 10 },
    };
    expect(liveFacts(live({ presence }), false)).toEqual({ link: "online", latencyMs: 9, battery: null });
    expect(liveFacts(live({ presence }), true)).toEqual({ link: "stale", latencyMs: null, battery: null });
    const offline = { ...presence, status: "offline" as const };
    expect(liveFacts(live({ presence: offline }), true).link).toBe("offline");
    expect(liveFacts(live(), true).link).toBeNull();
  });
});
