import { describe, expect, it } from "vitest";
import type { LiveFrame, LivePresence, Telemetry } from "../src/generated/contracts";
import { LiveStore } from "../src/live/store";

function harness() {
  let clock = 0;
  const frames: (() => void)[] = [];
  const painted: (() => void)[] = [];
  const store = new LiveStore({
    staleMs: 3000,
    trailLength: 3,
    now: () => clock,
    beforePaint: (cb) => frames.push(cb),
    afterPaint: (cb) => painted.push(cb),
  });
  const seen: number[][] = [];
  let alarmsChanged = 0;
  store.addListener({ vehicles: (ids) => seen.push([...ids]), alarms: () => (alarmsChanged += 1) });
  return {
    store,
    seen,
    alarms: () => alarmsChanged,
    tick: (ms: number) => (clock += ms),
    frame: () => {
      for (const f of frames.splice(0)) f();
    },
    paint: () => {
      for (const f of painted.splice(0)) f();
    },
    at: () => clock,
  };
}

function telemetry(seq: number, lat: number, extra: Partial<Telemetry> = {}): Telemetry {
  return {
    type: "telemetry",
    seq,
    state: "enroute",
    lat_deg: lat,
    lon_deg: 8.5,
    autopilot_connected: true,
    outbox_pending: 0,
    ...extra,
  };
}

function tm(vehicle: number, t: Telemetry): LiveFrame[number] {
  return { type: "telemetry", vehicle_id: vehicle, received_at: "2025-01-01T00:00:00Z", telemetry: t };
}

function presence(vehicle: number, connected: boolean): LivePresence {
  return {
    type: "presence",
    vehicle_id: vehicle,
    status: connected ? "online" : "offline",
    link: { connected, window_s: 10 },
  };
}

describe("live store", () => {
  it("coalesces a burst into one frame per animation frame and measures the latency to paint", () => {
    const h = harness();
    h.store.ingest([tm(1, telemetry(1, 47.1)), tm(2, telemetry(1, 47.2))], h.at());
    h.tick(5);
    h.store.ingest([tm(1, telemetry(2, 47.3))], h.at());
    expect(h.seen).toHaveLength(0);
    h.tick(5);
    h.frame();
    expect(h.seen).toEqual([[1, 2]]);
    expect(h.store.vehicles.get(1)?.telemetry?.seq).toBe(2);
    h.tick(2);
    h.paint();
    // The earliest unshown message of each vehicle counts: 12 ms for both.
    expect(h.store.renderLatency.values()).toEqual([12, 12]);
    // The frame itself: from its callbacks at 10 ms to after its paint at 12 ms.
    expect(h.store.frameWork.values()).toEqual([2]);
  });

  it("takes a tick's frame: each vehicle's newest telemetry among every other message, in order", () => {
    const h = harness();
    const events: string[] = [];
    h.store.addListener({ event: (e) => events.push(e.event_id) });
    const warning = (id: string, vehicle: number) =>
      ({
        type: "event",
        vehicle_id: vehicle,
        delivery_id: null,
        event_id: id,
        seq: 0,
        kind: "warning",
        state: "enroute",
        message: id,
        body: {},
        ts: "2025-01-01T00:00:00Z",
        received_at: "2025-01-01T00:00:00Z",
      }) as const;
    // One frame of a lagging browser: what was superseded is counted, the rest is there.
    h.store.ingest(
      [
        { type: "dropped", count: 4 },
        warning("e1", 1),
        tm(2, telemetry(7, 47.2)),
        warning("e2", 2),
        tm(1, telemetry(9, 47.1)),
        presence(3, true),
      ],
      h.at(),
    );
    h.frame();
    expect(h.seen).toEqual([[2, 1, 3]]);
    expect(events).toEqual(["e1", "e2"]);
    expect([1, 2].map((id) => h.store.vehicles.get(id)?.telemetry?.seq)).toEqual([9, 7]);
    expect(h.store.droppedTelemetry).toBe(4);
  });

  it("keeps a bounded trail without repeating a still vehicle", () => {
    const h = harness();
    for (const [seq, lat] of [
      [1, 1],
      [2, 1],
      [3, 2],
      [4, 3],
      [5, 4],
    ])
      h.store.ingest([tm(7, telemetry(seq, lat))], 0);
    expect(h.store.vehicles.get(7)?.trail).toEqual([
      [2, 8.5],
      [3, 8.5],
      [4, 8.5],
    ]);
  });

  it("the initial state draws at once but does not count as latency", () => {
    const h = harness();
    h.store.ingest(
      [
        {
          type: "state",
          server_time: "2025-01-01T00:00:00Z",
          vehicles: [presence(3, true)],
          telemetry: [tm(3, telemetry(1, 47)) as never],
        },
      ],
      0,
    );
    h.frame();
    h.paint();
    expect(h.seen).toEqual([[3]]);
    expect(h.store.renderLatency.count).toBe(0);
  });

  it("greys a vehicle whose telemetry stopped", () => {
    const h = harness();
    h.store.ingest([tm(1, telemetry(1, 47))], h.at());
    h.frame();
    const v = h.store.vehicles.get(1)!;
    expect(h.store.isStale(v)).toBe(false);
    h.tick(3500);
    h.store.checkStale();
    h.frame();
    expect(h.store.isStale(v)).toBe(true);
    expect(h.seen.at(-1)).toEqual([1]);
  });

  it("a lost GCS link raises an alarm that outlives the restore until acknowledged", () => {
    const h = harness();
    h.store.ingest([presence(1, false)], 0);
    expect(h.store.alarms.list()).toHaveLength(0); // offline since before we looked: no alarm
    h.store.ingest([presence(1, true)], 0);
    h.store.ingest([presence(1, false)], 0);
    const [alarm] = h.store.alarms.list();
    expect(alarm).toMatchObject({ kind: "gcs_link", vehicleId: 1, restoredAt: null });
    h.store.ingest([presence(1, false)], 0); // repeated presence: still one alarm
    h.store.ingest([presence(1, true)], 0);
    expect(h.store.alarms.list()).toHaveLength(1);
    expect(h.store.alarms.list()[0].restoredAt).not.toBeNull();
    h.store.acknowledge(alarm.key);
    expect(h.store.alarms.list()).toHaveLength(0);
    expect(h.alarms()).toBe(3); // raised, restored, acknowledged
  });

  it("an acknowledged alarm is not raised again until the link comes back and drops again", () => {
    const h = harness();
    h.store.ingest([presence(1, true), presence(1, false)], 0);
    h.store.acknowledge(h.store.alarms.list()[0].key);
    h.store.ingest([presence(1, false)], 0);
    expect(h.store.alarms.list()).toHaveLength(0);
    h.store.ingest([presence(1, true), presence(1, false)], 0);
    expect(h.store.alarms.list()).toHaveLength(1);
  });

  it("a geofence breach and an obstacle ahead are alarms that stay until acknowledged", () => {
    const h = harness();
    const event = (seq: number, kind: "geofence_breach" | "obstacle_detected" | "waypoint_reached", message: string) =>
      ({
        type: "event",
        vehicle_id: 2,
        delivery_id: 7,
        event_id: `e${seq}`,
        seq,
        kind,
        state: "enroute",
        message,
        body: {},
        ts: "2025-01-01T00:00:00Z",
        received_at: "2025-01-01T00:00:00Z",
      }) as const;
    h.store.ingest([event(1, "waypoint_reached", "reached item 1 of 3")], 0);
    expect(h.store.alarms.list()).toHaveLength(0);
    h.store.ingest(
      [event(2, "obstacle_detected", "obstacle 29 m ahead"), event(3, "geofence_breach", "geofence breached")],
      0,
    );
    expect(h.store.alarms.list()).toMatchObject([
      { kind: "obstacle_detected", vehicleId: 2, message: "obstacle 29 m ahead", event: true, restoredAt: null },
      { kind: "geofence_breach", vehicleId: 2, message: "geofence breached", event: true },
    ]);
    h.store.ingest([event(4, "obstacle_detected", "obstacle 12 m ahead")], 0); // the newer one replaces it
    expect(h.store.alarms.list().map((a) => a.message)).toEqual(["geofence breached", "obstacle 12 m ahead"]);
    for (const a of h.store.alarms.list()) h.store.acknowledge(a.key);
    expect(h.store.alarms.list()).toHaveLength(0);
  });

  it("a geofence breach alarm names the zones the event names and what PX4 does", () => {
    const h = harness();
    const breach = (seq: number, body: Record<string, unknown>) =>
      ({
        type: "event",
        vehicle_id: 2,
        delivery_id: 7,
        event_id: `b${seq}`,
        seq,
        kind: "geofence_breach",
        state: "hold",
        message: "geofence breached (Geofence: approaching or outside geofence): PX4 GF_ACTION 2",
        body,
        ts: "2025-01-01T00:00:00Z",
        received_at: "2025-01-01T00:00:00Z",
      }) as const;
    h.store.ingest([breach(1, { zones: ["operating area"], gf_action: 2 })], 0);
    expect(h.store.alarms.list().map((a) => a.message)).toEqual(["geofence breached at operating area: PX4 holds"]);
    h.store.ingest([breach(2, { zones: ["helipad", "school"], gf_action: 3 })], 0);
    expect(h.store.alarms.list().map((a) => a.message)).toEqual([
      "geofence breached at helipad, school: PX4 returns home",
    ]);
    // An event that names no zone (an older agent) keeps its own message.
    h.store.ingest([breach(3, { gf_action: 2 })], 0);
    expect(h.store.alarms.list().map((a) => a.message)).toEqual([
      "geofence breached (Geofence: approaching or outside geofence): PX4 GF_ACTION 2",
    ]);
  });

  it("a loss of separation is an alarm on each vehicle, per other vehicle, restored when apart", () => {
    const h = harness();
    const separation = (seq: number, vehicle: number, other: number, lost: boolean, message: string) =>
      ({
        type: "event",
        vehicle_id: vehicle,
        delivery_id: 10 + vehicle,
        event_id: `s${seq}`,
        seq: 0,
        kind: "separation",
        state: "enroute",
        message,
        body: { lost, other_vehicle_id: other },
        ts: `2025-01-01T00:00:0${seq}Z`,
        received_at: `2025-01-01T00:00:0${seq}Z`,
      }) as const;
    h.store.ingest(
      [separation(1, 1, 2, true, "separation lost: 'b' is 18 m away"), separation(1, 2, 1, true, "lost")],
      0,
    );
    h.store.ingest([separation(2, 1, 3, true, "separation lost: 'c' is 25 m away")], 0);
    expect(h.store.alarms.list()).toMatchObject([
      { kind: "separation", vehicleId: 1, key: "separation:1:2", restoredAt: null, event: false },
      { kind: "separation", vehicleId: 2, key: "separation:2:1", restoredAt: null },
      { kind: "separation", vehicleId: 1, key: "separation:1:3", restoredAt: null },
    ]);
    h.store.ingest([separation(3, 1, 2, false, "separation regained"), separation(3, 2, 1, false, "regained")], 0);
    expect(h.store.alarms.isActive("separation", 1)).toBe(false); // keyed by the pair, not the vehicle
    const [withB, fromA, withC] = h.store.alarms.list();
    expect([withB.restoredAt, fromA.restoredAt, withC.restoredAt]).toEqual([
      new Date("2025-01-01T00:00:03Z"),
      new Date("2025-01-01T00:00:03Z"),
      null,
    ]);
    expect(withB.message).toBe("separation lost: 'b' is 18 m away"); // what happened stays on screen
    h.store.ingest([separation(4, 1, 2, true, "separation lost again")], 0);
    expect(h.store.alarms.list().find((a) => a.key === "separation:1:2")).toMatchObject({ restoredAt: null });
  });

  it("an autopilot link that is down at first sight raises an alarm", () => {
    const h = harness();
    h.store.ingest([tm(4, telemetry(1, 47, { autopilot_connected: false }))], 0);
    expect(h.store.alarms.list()).toMatchObject([
      { kind: "autopilot_link", vehicleId: 4, message: "autopilot not connected" },
    ]);
    h.store.ingest(
      [tm(4, telemetry(2, 47, { autopilot_connected: true })), tm(4, telemetry(3, 47, { autopilot_connected: false }))],
      0,
    );
    expect(h.store.alarms.list()).toMatchObject([
      { kind: "autopilot_link", vehicleId: 4, message: "autopilot link lost", restoredAt: null },
    ]);
  });

  it("an offline vehicle's last telemetry raises no autopilot alarm", () => {
    const h = harness();
    h.store.ingest(
      [
        {
          type: "state",
          server_time: "2025-01-01T00:00:00Z",
          vehicles: [presence(5, false)],
          telemetry: [tm(5, telemetry(1, 47, { autopilot_connected: false })) as never],
        },
      ],
      0,
    );
    expect(h.store.alarms.list()).toEqual([]);
  });

  it("losing the live stream itself is an alarm too", () => {
    const h = harness();
    h.store.setLinkState("open");
    h.store.setLinkState("closed");
    expect(h.store.alarms.list()).toMatchObject([{ kind: "live_stream", vehicleId: null }]);
    h.store.setLinkState("open");
    expect(h.store.alarms.list()[0].restoredAt).not.toBeNull();
  });
});
