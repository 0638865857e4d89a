import { describe, expect, it } from "vitest";
import type { LiveFrame } from "../src/generated/contracts";
import { LiveStore } from "../src/live/store";

function store(): LiveStore {
  return new LiveStore({
    staleMs: 3000,
    trailLength: 3,
    now: () => 0,
    beforePaint: () => {},
    afterPaint: () => {},
  });
}

const MESSAGE =
  "airspace changed in flight: leg 2 (point 2 (waypoint) → point 3 (destination), outbound) crosses " +
  "keep-out zone 'crane' (zone 4): …; PX4 holds at the fence's edge (GF_ACTION 2)";

function airspaceChanged(seq: number, body: Record<string, unknown>): LiveFrame[number] {
  return {
    type: "event",
    vehicle_id: 3,
    delivery_id: 9,
    event_id: `a${seq}`,
    seq: 0,
    kind: "airspace_changed",
    state: "enroute",
    message: MESSAGE,
    body,
    ts: "2025-01-01T00:00:00Z",
    received_at: "2025-01-01T00:00:00Z",
  };
}

describe("a zone written in flight", () => {
  it("is an alarm naming the zone, the leg and what PX4 does at its edge", () => {
    const live = store();
    live.ingest([airspaceChanged(1, { zone_name: "crane", leg: 2, direction: "outbound", gf_action: 2 })], 0);
    expect(live.alarms.list()).toMatchObject([
      {
        kind: "airspace_changed",
        vehicleId: 3,
        message: "airspace changed: 'crane' on leg 2 outbound, PX4 holds at its edge",
        event: true,
        restoredAt: null,
      },
    ]);
    // The newer one replaces it; it stays until acknowledged.
    live.ingest([airspaceChanged(2, { zone_name: "mast", leg: 1, direction: "return", in_fence: false })], 0);
    const [alarm] = live.alarms.list();
    expect(live.alarms.list()).toHaveLength(1);
    expect(alarm?.message).toBe("airspace changed: 'mast' on leg 1 return, not in the vehicle's fence: PX4 flies on");
    live.acknowledge(alarm?.key ?? "");
    expect(live.alarms.list()).toHaveLength(0);
  });

  it("keeps the event's own words when the body names no zone and leg", () => {
    const live = store();
    live.ingest([airspaceChanged(1, {})], 0);
    expect(live.alarms.list().map((a) => a.message)).toEqual([MESSAGE]);
  });
});
