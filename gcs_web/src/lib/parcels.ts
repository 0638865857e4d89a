/**
 * The parcels screen's dispatch fields: the destination-pad choices, the priority's range
 * (the API's ParcelCreate), what the list shows of both, whether a parcel waits in the
 * dispatch queue, and the request bodies the forms send. Pure, so it is tested alone.
 */

import type { Pad, Parcel } from "../api/types";
import type { ParcelStatus, ParcelUpdate } from "../generated/contracts";
import { fmtPriority } from "./dispatch";

/** The API's priority range and default (gcs_server/schemas/parcels.py): higher goes first. */
export const PRIORITY = { min: -100, max: 100, default: 0 } as const;

/** The pad select's value for "no destination pad": the parcel is not queued for dispatch. */
export const NO_PAD = "";

/** Statuses the dispatch queue takes (gcs_server services/parcels.py DISPATCHABLE). */
const DISPATCHABLE: ReadonlySet<ParcelStatus> = new Set(["registered", "returned"]);

export interface Option {
  value: string;
  label: string;
}

/**
 * The destination-pad select's options: "none" first, then the pads in the API's order (by
 * name). A parcel's own pad missing from the list (registered since it was read) is kept,
 * so that saving the other field never drops it.
 */
export function padOptions(pads: readonly Pad[], current: number | null = null): Option[] {
  const options = [
    { value: NO_PAD, label: "None: not queued for dispatch" },
    ...pads.map((p) => ({ value: String(p.id), label: p.name })),
  ];
  if (current !== null && !pads.some((p) => p.id === current)) {
    options.push({ value: String(current), label: `pad #${current}` });
  }
  return options;
}

/** A pad's name for the list; a pad registered since the screen read the pads shows its id. */
export function padLabel(padId: number | null, pads: ReadonlyMap<number, Pad>): string {
  if (padId === null) return "—";
  return pads.get(padId)?.name ?? `pad #${padId}`;
}

/** Whether the parcel waits in `GET /api/dispatch/queue`: a pad, and not on a delivery or finished. */
export function isQueued(p: Pick<Parcel, "status" | "destination_pad_id">): boolean {
  return p.destination_pad_id !== null && DISPATCHABLE.has(p.status);
}

/**
 * Whether an operator may change the parcel's pad and priority. The API allows it for a
 * parcel with a planned delivery too, but that delivery's route already ends on the old
 * pad, so the screen offers it only while dispatch can still act on the change.
 */
export function canEditDispatch(status: ParcelStatus): boolean {
  return DISPATCHABLE.has(status);
}

/** The pad and priority as the list shows them: "Clinic roof", "+5"; "—" and "0" by default. */
export function dispatchCells(p: Pick<Parcel, "destination_pad_id" | "priority">, pads: ReadonlyMap<number, Pad>) {
  return { pad: padLabel(p.destination_pad_id, pads), priority: fmtPriority(p.priority) };
}

/** The select's value as the API's pad id. */
export function padId(raw: string): number | null {
  const n = Number(raw);
  return raw === NO_PAD || !Number.isInteger(n) ? null : n;
}

/**
 * The priority field as the API takes it: an empty field is the default, anything else
 * goes as typed (a fraction or text as null), so that the API's refusal names the field.
 */
export function priorityValue(raw: string): number | null {
  const text = raw.trim();
  if (text === "") return PRIORITY.default;
  const n = Number(text);
  return Number.isFinite(n) ? n : null;
}

export interface DispatchFields {
  destination_pad_id: number | null;
  /** Null when unreadable: the API refuses it at the field. */
  priority: number | null;
}

/** The registration form's dispatch fields. */
export function dispatchFields(padRaw: string, priorityRaw: string): DispatchFields {
  return { destination_pad_id: padId(padRaw), priority: priorityValue(priorityRaw) };
}

/** The PATCH body for an edit: only what differs from the parcel (the API changes only the fields given). */
export function dispatchChanges(
  p: Pick<Parcel, "destination_pad_id" | "priority">,
  padRaw: string,
  priorityRaw: string,
): ParcelUpdate {
  const wanted = dispatchFields(padRaw, priorityRaw);
  const out: ParcelUpdate = {};
  if (wanted.destination_pad_id !== p.destination_pad_id) out.destination_pad_id = wanted.destination_pad_id;
  if (wanted.priority !== p.priority) out.priority = wanted.priority;
  return out;
}

/** What the notice says of a parcel just registered or changed: where dispatch takes it, or that it will not. */
export function queueNote(
  p: Pick<Parcel, "status" | "destination_pad_id" | "priority">,
  pads: ReadonlyMap<number, Pad>,
): string {
  if (!isQueued(p)) return "It has no destination pad and is not queued for dispatch.";
  return `Queued for dispatch to ${padLabel(p.destination_pad_id, pads)}, priority ${fmtPriority(p.priority)}.`;
}
