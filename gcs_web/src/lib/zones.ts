/**
 * Airspace zones in the UI: what a zone looks like on the map, what the GCS's 422 says
 * about a route's legs (gcs_server/airspace/check.py), the body of a drawn zone, and the
 * editor's draft of a stored one (its fields, its outline moved corner by corner).
 */

import type {
  CircleGeometry,
  GeoPoint,
  LatLon,
  PolygonGeometry,
  ZoneIn,
  ZoneKind,
  ZoneOut,
} from "../generated/contracts";
import { distanceM } from "./geo";

export interface LegViolation {
  /** 1-based: leg k joins point k and point k + 1. */
  leg: number;
  direction: "outbound" | "return";
  zone_id: number | null;
  zone_name: string;
  message: string;
}

const KIND_LABELS: Record<ZoneKind, string> = {
  keep_out: "keep-out zone",
  keep_in: "keep-in area",
  obstacle: "obstacle",
};

export const ZONE_COLOURS: Record<ZoneKind, string> = { keep_out: "#c62828", keep_in: "#2e7d32", obstacle: "#6d4c41" };

export function zoneTitle(zone: Pick<ZoneOut, "name" | "kind" | "floor_amsl_m" | "ceiling_amsl_m">): string {
  return `${zone.name} (${KIND_LABELS[zone.kind]}, ${zone.floor_amsl_m.toFixed(0)}–${zone.ceiling_amsl_m.toFixed(0)} m AMSL)`;
}

/** The leg violations of a 422 from a route check or a delivery save; none for other bodies. */
export function legViolations(body: unknown): LegViolation[] {
  const list = (body as { violations?: unknown } | null)?.violations;
  if (!Array.isArray(list)) return [];
  return list.filter(
    (v): v is LegViolation =>
      typeof v === "object" &&
      v !== null &&
      Number.isInteger((v as LegViolation).leg) &&
      typeof (v as LegViolation).message === "string",
  );
}

/** 0-based indices of the legs (point i → i + 1) that meet a zone, out or back. */
export function violatingLegs(violations: readonly LegViolation[], pointCount: number): Set<number> {
  return new Set(violations.map((v) => v.leg - 1).filter((i) => i >= 0 && i < pointCount - 1));
}

/** A drawn polygon as the body of POST /api/zones; refuses what the GCS would refuse anyway. */
export function polygonZone(
  name: string,
  kind: ZoneKind,
  floor: number,
  ceiling: number,
  corners: readonly Pick<GeoPoint, "lat" | "lon">[],
): ZoneIn {
  if (corners.length < 3) throw new Error("a zone needs at least 3 corners: click the map to add them");
  const [a, b, c, ...rest] = corners.map((p) => ({ lat: p.lat, lon: p.lon }));
  return zoneBody({
    name,
    kind,
    reason: "",
    floor,
    ceiling,
    activeFrom: "",
    activeUntil: "",
    geometry: { type: "polygon", vertices: [a, b, c, ...rest] },
  });
}

export type ZoneGeometry = PolygonGeometry | CircleGeometry;

/** What the zone editor holds: the form's values and the outline as moved so far. */
export interface ZoneDraft {
  name: string;
  reason: string;
  kind: ZoneKind;
  floor: number;
  ceiling: number;
  /** `datetime-local` values in the browser's time zone; "" for none. */
  activeFrom: string;
  activeUntil: string;
  geometry: ZoneGeometry;
}

/** The editor's starting draft of a stored zone. */
export function draftOf(zone: ZoneOut): ZoneDraft {
  return {
    name: zone.name,
    reason: zone.reason,
    kind: zone.kind,
    floor: zone.floor_amsl_m,
    ceiling: zone.ceiling_amsl_m,
    activeFrom: localInputValue(zone.active_from),
    activeUntil: localInputValue(zone.active_until),
    geometry: copyGeometry(zone.geometry),
  };
}

function copyGeometry(g: ZoneGeometry): ZoneGeometry {
  if (g.type === "circle") return { type: "circle", center: { ...g.center }, radius_m: g.radius_m };
  const [a, b, c, ...rest] = g.vertices.map((v) => ({ lat: v.lat, lon: v.lon }));
  return { type: "polygon", vertices: [a, b, c, ...rest] };
}

/** A draft as the body of POST or PUT /api/zones; refuses what the GCS would refuse anyway. */
export function zoneBody(d: ZoneDraft): ZoneIn {
  if (!d.name.trim()) throw new Error("give the zone a name");
  if (!Number.isFinite(d.floor) || !Number.isFinite(d.ceiling)) throw new Error("give the floor and the ceiling");
  if (!(d.floor < d.ceiling)) throw new Error("the floor must be below the ceiling");
  const g = d.geometry;
  if (g.type === "circle") {
    if (!(Number.isFinite(g.radius_m) && g.radius_m > 0)) throw new Error("a circle needs a radius above 0 m");
  } else {
    if (new Set(g.vertices.map((v) => `${v.lat},${v.lon}`)).size < 3)
      throw new Error("a polygon needs at least 3 distinct corners");
    if (selfIntersects(g.vertices)) throw new Error("the outline's edges cross: move the corners apart");
  }
  const activeFrom = isoOfLocalInput(d.activeFrom);
  const activeUntil = isoOfLocalInput(d.activeUntil);
  if (activeFrom && activeUntil && !(Date.parse(activeFrom) < Date.parse(activeUntil)))
    throw new Error("the active window must end after it starts");
  return {
    name: d.name.trim(),
    kind: d.kind,
    reason: d.reason.trim(),
    geometry: copyGeometry(g),
    floor_amsl_m: d.floor,
    ceiling_amsl_m: d.ceiling,
    active_from: activeFrom,
    active_until: activeUntil,
  };
}

function cross(o: LatLon, a: LatLon, b: LatLon): number {
  return (a.lon - o.lon) * (b.lat - o.lat) - (a.lat - o.lat) * (b.lon - o.lon);
}

function onSegment(p: LatLon, a: LatLon, b: LatLon): boolean {
  return (
    Math.min(a.lon, b.lon) <= p.lon &&
    p.lon <= Math.max(a.lon, b.lon) &&
    Math.min(a.lat, b.lat) <= p.lat &&
    p.lat <= Math.max(a.lat, b.lat)
  );
}

function segmentsMeet(a: LatLon, b: LatLon, c: LatLon, d: LatLon): boolean {
  const d1 = cross(c, d, a);
  const d2 = cross(c, d, b);
  const d3 = cross(a, b, c);
  const d4 = cross(a, b, d);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return true;
  return (
    (d1 === 0 && onSegment(a, c, d)) ||
    (d2 === 0 && onSegment(b, c, d)) ||
    (d3 === 0 && onSegment(c, a, b)) ||
    (d4 === 0 && onSegment(d, a, b))
  );
}

/**
 * Whether two edges of the closed outline cross or touch, other than neighbours at their
 * shared corner: the GCS refuses such a polygon (shapely's `is_valid`). Degrees are a
 * plane here; an affine view of a few kilometres changes no crossing.
 */
export function selfIntersects(vertices: readonly LatLon[]): boolean {
  const n = vertices.length;
  for (let i = 0; i < n; i++) {
    const a = vertices[i];
    const b = vertices[(i + 1) % n];
    for (let j = i + 1; j < n; j++) {
      const adjacent = j === i + 1 || (i === 0 && j === n - 1);
      if (adjacent) continue;
      if (segmentsMeet(a, b, vertices[j], vertices[(j + 1) % n])) return true;
    }
  }
  return false;
}

/** The outline with corner `index` moved to `to`. */
export function moveVertex(g: PolygonGeometry, index: number, to: LatLon): PolygonGeometry {
  const moved = g.vertices.map((v, i) => (i === index ? { lat: to.lat, lon: to.lon } : { ...v }));
  const [a, b, c, ...rest] = moved;
  return { type: "polygon", vertices: [a, b, c, ...rest] };
}

/** The circle moved to centre `to`, its radius kept. */
export function moveCentre(g: CircleGeometry, to: LatLon): CircleGeometry {
  return { type: "circle", center: { lat: to.lat, lon: to.lon }, radius_m: g.radius_m };
}

/** The circle whose edge passes through `edge`, its centre kept; metres rounded to 0.1. */
export function radiusThrough(g: CircleGeometry, edge: LatLon): CircleGeometry {
  return { ...g, center: { ...g.center }, radius_m: Math.round(distanceM(g.center, edge) * 10) / 10 };
}

const pad = (n: number) => String(n).padStart(2, "0");

/** An ISO time as the value of a `datetime-local` input (the browser's time zone); "" for none. */
export function localInputValue(iso: string | null): string {
  if (!iso) return "";
  const t = new Date(iso);
  if (Number.isNaN(t.getTime())) return "";
  return `${t.getFullYear()}-${pad(t.getMonth() + 1)}-${pad(t.getDate())}T${pad(t.getHours())}:${pad(t.getMinutes())}`;
}

/** A `datetime-local` value (the browser's time zone) as ISO 8601 in UTC; null for none. */
export function isoOfLocalInput(value: string): string | null {
  if (!value.trim()) return null;
  const t = new Date(value);
  if (Number.isNaN(t.getTime())) throw new Error(`not a date and time: ${value}`);
  return t.toISOString();
}

/**
 * Whether the zone is in force at `at`: from `active_from` (none: always was) until
 * `active_until` (none: for good), both ends included as the GCS's checks take them.
 */
export function activeAt(zone: Pick<ZoneOut, "active_from" | "active_until">, at: Date): boolean {
  const t = at.getTime();
  if (zone.active_from && Date.parse(zone.active_from) > t) return false;
  return !(zone.active_until && Date.parse(zone.active_until) < t);
}
