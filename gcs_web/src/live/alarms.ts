/**
 * Persistent alarms. A lost link raises an alarm that stays on screen until an
 * operator acknowledges it, even if the link comes back meanwhile (it then reads
 * "restored"): a short outage must not pass unseen. An agent's safety events (a geofence
 * breach, an obstacle ahead) raise alarms too, and so does the GCS's `airspace_changed` (a
 * zone written in flight meets the route); they have nothing to restore and stay
 * until acknowledged, the latest of a kind replacing the one before. A loss of separation
 * between two vehicles (the GCS's `separation` events) is an alarm on each of them, one
 * per other vehicle, restored when they are apart again.
 */

import type { EventKind } from "../generated/contracts";

export type AlarmKind = "gcs_link" | "autopilot_link" | "live_stream" | "separation" | EventAlarmKind;

/** Event kinds that are alarms. */
export const EVENT_ALARMS = [
  "geofence_breach",
  "obstacle_detected",
  "airspace_changed",
] as const satisfies readonly EventKind[];
export type EventAlarmKind = (typeof EVENT_ALARMS)[number];

export function isEventAlarm(kind: string): kind is EventAlarmKind {
  return (EVENT_ALARMS as readonly string[]).includes(kind);
}

export interface Alarm {
  key: string;
  vehicleId: number | null;
  kind: AlarmKind;
  message: string;
  raisedAt: Date;
  restoredAt: Date | null;
  /** Raised by an event (nothing to restore), not by a lasting condition. */
  event: boolean;
}

/** `about`: what else the alarm is about (the other vehicle of a loss of separation). */
export function alarmKey(kind: AlarmKind, vehicleId: number | null, about: number | null = null): string {
  return `${kind}:${vehicleId ?? "gcs"}${about === null ? "" : `:${about}`}`;
}

export class AlarmBook {
  private readonly alarms = new Map<string, Alarm>();

  /** Raise (or re-raise after a restore) the alarm; returns true when the list changed. */
  raise(kind: AlarmKind, vehicleId: number | null, message: string, at: Date, about: number | null = null): boolean {
    const key = alarmKey(kind, vehicleId, about);
    const existing = this.alarms.get(key);
    if (existing && existing.restoredAt === null) return false;
    this.alarms.set(key, { key, vehicleId, kind, message, raisedAt: at, restoredAt: null, event: false });
    return true;
  }

  /** An alarming event: raised even if one of its kind is on screen (the newer one replaces it). */
  raiseEvent(kind: EventAlarmKind, vehicleId: number, message: string, at: Date): void {
    const key = alarmKey(kind, vehicleId);
    this.alarms.delete(key); // listed after the alarms raised before it
    this.alarms.set(key, { key, vehicleId, kind, message, raisedAt: at, restoredAt: null, event: true });
  }

  /** The condition ended: the alarm stays, marked restored, until acknowledged. */
  restore(kind: AlarmKind, vehicleId: number | null, at: Date, about: number | null = null): boolean {
    const alarm = this.alarms.get(alarmKey(kind, vehicleId, about));
    if (!alarm || alarm.restoredAt !== null) return false;
    alarm.restoredAt = at;
    return true;
  }

  acknowledge(key: string): boolean {
    return this.alarms.delete(key);
  }

  isActive(kind: AlarmKind, vehicleId: number | null): boolean {
    const alarm = this.alarms.get(alarmKey(kind, vehicleId));
    return !!alarm && alarm.restoredAt === null;
  }

  list(): Alarm[] {
    return [...this.alarms.values()].sort((a, b) => a.raisedAt.getTime() - b.raisedAt.getTime());
  }
}

/** What PX4 does on a breach for each GF_ACTION (its failsafe's `fromGfActParam`). */
const GF_ACTIONS: Record<number, string> = {
  0: "takes no action",
  1: "warns only",
  2: "holds",
  3: "returns home",
  4: "terminates the flight",
  5: "lands",
};

/**
 * The alarm's text for an alarming event. A geofence breach names the zones the event body
 * says were broken (`zones`, which the agent works out: PX4 itself never says which) and
 * what PX4 does about it (`gf_action`); a changed airspace names the zone, the leg and what
 * PX4 does at the fence's edge (`airspaceAlarmMessage`); otherwise, and for other events, the
 * event's message.
 */
export function eventAlarmMessage(
  kind: EventAlarmKind,
  message: string,
  body: Readonly<Record<string, unknown>>,
): string {
  if (kind === "airspace_changed") return airspaceAlarmMessage(message, body);
  if (kind !== "geofence_breach") return message;
  const zones = Array.isArray(body.zones) ? body.zones.filter((z): z is string => typeof z === "string" && !!z) : [];
  if (!zones.length) return message;
  const action = typeof body.gf_action === "number" ? GF_ACTIONS[body.gf_action] : undefined;
  return `geofence breached at ${zones.join(", ")}${action ? `: PX4 ${action}` : ""}`;
}

/**
 * A zone written in flight meets the route (the GCS's `airspace_changed`): "airspace changed:
 * 'crane' on leg 2 outbound, PX4 holds at its edge". A zone PX4's fence does not hold
 * (`in_fence` false: an obstacle) is flown on into unless the operator acts; a body without
 * the zone and the leg keeps the event's message.
 */
function airspaceAlarmMessage(message: string, body: Readonly<Record<string, unknown>>): string {
  const { zone_name: zone, leg, direction, gf_action: gfAction, in_fence: inFence } = body;
  if (typeof zone !== "string" || !zone || typeof leg !== "number") return message;
  const where = `airspace changed: '${zone}' on leg ${leg}${typeof direction === "string" ? ` ${direction}` : ""}`;
  if (inFence === false) return `${where}, not in the vehicle's fence: PX4 flies on`;
  const action = typeof gfAction === "number" ? GF_ACTIONS[gfAction] : undefined;
  return action ? `${where}, PX4 ${action} at its edge` : where;
}
