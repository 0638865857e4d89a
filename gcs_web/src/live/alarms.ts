/**
 * Persistent link alarms. A lost link raises an alarm that stays on screen until an
 * operator acknowledges it, even if the link comes back meanwhile (it then reads
 * "restored"): a short outage must not pass unseen.
 */

export type AlarmKind = "gcs_link" | "autopilot_link" | "live_stream";

export interface Alarm {
  key: string;
  vehicleId: number | null;
  kind: AlarmKind;
  message: string;
  raisedAt: Date;
  restoredAt: Date | null;
}

export function alarmKey(kind: AlarmKind, vehicleId: number | null): string {
  return `${kind}:${vehicleId ?? "gcs"}`;
}

export class AlarmBook {
  private readonly alarms = new Map<string, Alarm>();

  /** Raise (or re-raise after a restore) the alarm; returns true when the list changed. */
  raise(kind: AlarmKind, vehicleId: number | null, message: string, at: Date): boolean {
    const key = alarmKey(kind, vehicleId);
    const existing = this.alarms.get(key);
    if (existing && existing.restoredAt === null) return false;
    this.alarms.set(key, { key, vehicleId, kind, message, raisedAt: at, restoredAt: null });
    return true;
  }

  /** The condition ended: the alarm stays, marked restored, until acknowledged. */
  restore(kind: AlarmKind, vehicleId: number | null, at: Date): boolean {
    const alarm = this.alarms.get(alarmKey(kind, vehicleId));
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
