/**
 * What the browser knows live: per vehicle its presence (link health) and latest
 * telemetry, a short trail, and the link alarms. The GCS sends a frame a tick with each
 * changed vehicle's newest telemetry and every other message (skydrop_contracts/live.py);
 * the store tells listeners once per animation frame which vehicles changed, then records
 * how long each message took to reach the screen.
 */

import type {
  LiveCommand,
  LiveDelivery,
  LiveEvent,
  LiveFrame,
  LivePresence,
  LiveSnapshot,
  Telemetry,
} from "../generated/contracts";
import { SampleWindow } from "../lib/stats";
import { AlarmBook, eventAlarmMessage, isEventAlarm } from "./alarms";
import type { LinkState } from "./socket";

export interface VehicleLive {
  id: number;
  presence: LivePresence | null;
  telemetry: Telemetry | null;
  /** performance.now() when the latest telemetry arrived (the browser's own clock). */
  telemetryAt: number | null;
  /** Recent positions, oldest first, [lat, lon]. */
  trail: [number, number][];
  /** Positions ever added to the trail, so a map can append only the new ones. */
  trailAdded: number;
}

export interface LiveListener {
  /** Once per frame with the vehicles whose data changed (or went stale). */
  vehicles?(ids: ReadonlySet<number>): void;
  event?(e: LiveEvent): void;
  command?(c: LiveCommand): void;
  delivery?(d: LiveDelivery): void;
  snapshot?(s: LiveSnapshot): void;
  alarms?(): void;
  link?(state: LinkState): void;
}

export interface StoreOptions {
  /** Telemetry older than this is shown greyed, ms. */
  staleMs: number;
  trailLength: number;
  now?: () => number;
  /** Runs `cb` before the next paint (requestAnimationFrame). */
  beforePaint?: (cb: () => void) => void;
  /** Runs `cb` after the frame has been painted. */
  afterPaint?: (cb: () => void) => void;
}

function afterPaintDefault(cb: () => void): void {
  // A message posted from a frame callback is delivered after that frame's rendering.
  const channel = new MessageChannel();
  channel.port1.onmessage = () => cb();
  channel.port2.postMessage(null);
}

export class LiveStore {
  readonly vehicles = new Map<number, VehicleLive>();
  readonly alarms = new AlarmBook();
  /** Time from a telemetry message's arrival to the frame showing it, ms. */
  readonly renderLatency = new SampleWindow(20_000);
  /** Main-thread time of each frame that drew live updates: listeners, style, layout, paint, ms. */
  readonly frameWork = new SampleWindow(20_000);
  linkState: LinkState = "connecting";
  droppedTelemetry = 0;

  private readonly listeners = new Set<LiveListener>();
  private readonly changed = new Set<number>();
  /** Earliest arrival not yet shown, per vehicle. */
  private readonly unshown = new Map<number, number>();
  private readonly gcsLinkUp = new Map<number, boolean>();
  private readonly autopilotUp = new Map<number, boolean>();
  private readonly stale = new Set<number>();
  private frameRequested = false;
  private readonly now: () => number;
  private readonly beforePaint: (cb: () => void) => void;
  private readonly afterPaint: (cb: () => void) => void;

  constructor(private readonly opts: StoreOptions) {
    this.now = opts.now ?? (() => performance.now());
    this.beforePaint = opts.beforePaint ?? ((cb) => requestAnimationFrame(() => cb()));
    this.afterPaint = opts.afterPaint ?? afterPaintDefault;
  }

  addListener(listener: LiveListener): () => void {
    this.listeners.add(listener);
    return () => this.listeners.delete(listener);
  }

  vehicle(id: number): VehicleLive {
    let v = this.vehicles.get(id);
    if (!v) {
      v = { id, presence: null, telemetry: null, telemetryAt: null, trail: [], trailAdded: 0 };
      this.vehicles.set(id, v);
    }
    return v;
  }

  isStale(v: VehicleLive): boolean {
    return v.telemetryAt === null || this.now() - v.telemetryAt > this.opts.staleMs;
  }

  setLinkState(state: LinkState): void {
    this.linkState = state;
    const at = new Date();
    const changed =
      state === "closed"
        ? this.alarms.raise("live_stream", null, "connection to the ground station lost", at)
        : state === "open" && this.alarms.restore("live_stream", null, at);
    for (const l of this.listeners) l.link?.(state);
    if (changed) this.emitAlarms();
  }

  ingest(frame: LiveFrame, receivedAt: number): void {
    for (const msg of frame) {
      switch (msg.type) {
        case "state":
          for (const p of msg.vehicles) this.presence(p);
          for (const t of msg.telemetry) this.telemetry(t.vehicle_id, t.telemetry, receivedAt, false);
          break;
        case "telemetry":
          this.telemetry(msg.vehicle_id, msg.telemetry, receivedAt, true);
          break;
        case "presence":
          this.presence(msg);
          break;
        case "dropped":
          this.droppedTelemetry += msg.count;
          break;
        case "event":
          if (isEventAlarm(msg.kind)) {
            this.alarms.raiseEvent(
              msg.kind,
              msg.vehicle_id,
              eventAlarmMessage(msg.kind, msg.message, msg.body),
              new Date(msg.ts),
            );
            this.emitAlarms();
          } else if (msg.kind === "separation") {
            this.separation(msg);
          }
          for (const l of this.listeners) l.event?.(msg);
          break;
        case "command":
          for (const l of this.listeners) l.command?.(msg);
          break;
        case "delivery":
          for (const l of this.listeners) l.delivery?.(msg);
          break;
        case "snapshot":
          for (const l of this.listeners) l.snapshot?.(msg);
          break;
      }
    }
  }

  /** Called about once a second: greys vehicles whose telemetry stopped. */
  checkStale(): void {
    for (const v of this.vehicles.values()) {
      const stale = this.isStale(v);
      if (stale !== this.stale.has(v.id)) {
        if (stale) this.stale.add(v.id);
        else this.stale.delete(v.id);
        this.markChanged(v.id);
      }
    }
  }

  private telemetry(id: number, t: Telemetry, receivedAt: number, measure: boolean): void {
    const v = this.vehicle(id);
    v.telemetry = t;
    v.telemetryAt = receivedAt;
    this.stale.delete(id);
    if (t.lat_deg != null && t.lon_deg != null) {
      const last = v.trail[v.trail.length - 1];
      if (!last || last[0] !== t.lat_deg || last[1] !== t.lon_deg) {
        v.trail.push([t.lat_deg, t.lon_deg]);
        v.trailAdded += 1;
        if (v.trail.length > this.opts.trailLength) v.trail.splice(0, v.trail.length - this.opts.trailLength);
      }
    }
    // The autopilot link is only known while the agent's own link is up: the last words
    // of an offline vehicle say nothing about it now.
    if (v.presence?.status !== "offline") {
      this.linkTransition(this.autopilotUp, id, t.autopilot_connected, "autopilot_link", "autopilot link lost");
    }
    if (measure && !this.unshown.has(id)) this.unshown.set(id, receivedAt);
    this.markChanged(id);
  }

  private presence(p: LivePresence): void {
    const v = this.vehicle(p.vehicle_id);
    v.presence = p;
    const up = p.link.connected && p.status !== "offline";
    this.linkTransition(this.gcsLinkUp, p.vehicle_id, up, "gcs_link", "GCS link lost");
    if (p.link.autopilot_connected != null) {
      this.linkTransition(
        this.autopilotUp,
        p.vehicle_id,
        p.link.autopilot_connected,
        "autopilot_link",
        "autopilot link lost",
      );
    }
    this.markChanged(p.vehicle_id);
  }

  /** The GCS's tactical check: separation from another vehicle lost (`body.lost`) or regained. */
  private separation(e: LiveEvent): void {
    const other = typeof e.body.other_vehicle_id === "number" ? e.body.other_vehicle_id : null;
    const at = new Date(e.ts);
    const changed =
      e.body.lost === true
        ? this.alarms.raise("separation", e.vehicle_id, e.message, at, other)
        : this.alarms.restore("separation", e.vehicle_id, at, other);
    if (changed) this.emitAlarms();
  }

  /** Raise on up → down (or on first sight of a down autopilot), restore on down → up. */
  private linkTransition(
    book: Map<number, boolean>,
    id: number,
    up: boolean,
    kind: "gcs_link" | "autopilot_link",
    message: string,
  ): void {
    const before = book.get(id);
    if (before === up) return;
    book.set(id, up);
    const at = new Date();
    // An autopilot already down when this page first hears of the vehicle is worth an alarm
    // too, but it was never seen up here, so it is "not connected" rather than "lost".
    const firstSightDown = before === undefined && kind === "autopilot_link";
    const changed = up
      ? this.alarms.restore(kind, id, at)
      : (before === true && this.alarms.raise(kind, id, message, at)) ||
        (firstSightDown && this.alarms.raise(kind, id, "autopilot not connected", at));
    if (changed) this.emitAlarms();
  }

  acknowledge(key: string): void {
    if (this.alarms.acknowledge(key)) this.emitAlarms();
  }

  private emitAlarms(): void {
    for (const l of this.listeners) l.alarms?.();
  }

  private markChanged(id: number): void {
    this.changed.add(id);
    if (this.frameRequested) return;
    this.frameRequested = true;
    this.beforePaint(() => this.flush());
  }

  private flush(): void {
    const start = this.now();
    this.frameRequested = false;
    const ids = new Set(this.changed);
    this.changed.clear();
    for (const l of this.listeners) l.vehicles?.(ids);
    const arrivals = [...this.unshown.values()];
    this.unshown.clear();
    this.afterPaint(() => {
      const t = this.now();
      this.frameWork.push(t - start);
      for (const a of arrivals) this.renderLatency.push(t - a);
    });
  }
}
