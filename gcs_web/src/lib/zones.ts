/**
 * Airspace zones in the UI: what a zone looks like on the map, what the GCS's 422 says
 * about a route's legs (gcs_server/airspace/check.py), and the body of a drawn zone.
 */

import type { GeoPoint, ZoneIn, ZoneKind, ZoneOut } from "../generated/contracts";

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
  if (!name.trim()) throw new Error("give the zone a name");
  if (corners.length < 3) throw new Error("a zone needs at least 3 corners: click the map to add them");
  if (!(floor < ceiling)) throw new Error("the floor must be below the ceiling");
  const [a, b, c, ...rest] = corners.map((p) => ({ lat: p.lat, lon: p.lon }));
  return {
    name: name.trim(),
    kind,
    reason: "",
    geometry: { type: "polygon", vertices: [a, b, c, ...rest] },
    floor_amsl_m: floor,
    ceiling_amsl_m: ceiling,
  };
}
