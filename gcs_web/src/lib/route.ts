/**
 * The delivery route being edited: an ordered list of delivery points (dp_1 the start
 * pad, dp_n the destination marker), altitudes AMSL. Every operation returns a new
 * route so the editor can undo and the map can diff.
 */

import type { GeoPoint } from "../generated/contracts";
import { distance3dM, distanceM, isValidLatLon } from "./geo";

/** Route rules the GCS enforces (GET /api/config → route limits), mirrored for instant feedback. */
export interface RouteLimits {
  altAmslMinM: number;
  altAmslMaxM: number;
  maxHeightAboveStartM: number;
  minPointSpacingM: number;
  maxPoints: number;
}

/** The GCS defaults (gcs_server/config.py), used until the server's are known. */
export const DEFAULT_ROUTE_LIMITS: RouteLimits = {
  altAmslMinM: -450,
  altAmslMaxM: 5000,
  maxHeightAboveStartM: 120,
  minPointSpacingM: 1,
  maxPoints: 200,
};

export type Route = readonly GeoPoint[];

export interface Leg {
  from: number;
  to: number;
  horizontalM: number;
  climbM: number;
}

export interface RouteIssue {
  /** Index of the point the issue belongs to, or null for the whole route. */
  index: number | null;
  message: string;
}

function clampIndex(route: Route, index: number): void {
  if (!Number.isInteger(index) || index < 0 || index >= route.length) {
    throw new RangeError(`no delivery point ${index + 1}`);
  }
}

/**
 * Add a point. By default it becomes the new destination and the previous destination
 * becomes a waypoint; `index` inserts it before that position instead.
 */
export function addPoint(
  route: Route,
  point: GeoPoint,
  index: number = route.length,
  maxPoints: number = DEFAULT_ROUTE_LIMITS.maxPoints,
): Route {
  if (route.length >= maxPoints) throw new RangeError(`a route has at most ${maxPoints} points`);
  if (!isValidLatLon(point.lat, point.lon)) throw new RangeError("position outside WGS-84 range");
  const at = Math.max(0, Math.min(route.length, index));
  return [...route.slice(0, at), point, ...route.slice(at)];
}

/** Index before which a click near the route should be inserted: the closest leg's end. */
export function insertionIndex(route: Route, lat: number, lon: number): number {
  if (route.length < 2) return route.length;
  let best = route.length;
  let bestD = Infinity;
  for (let i = 0; i + 1 < route.length; i++) {
    const a = route[i];
    const b = route[i + 1];
    const d = distanceM(a, { lat, lon }) + distanceM({ lat, lon }, b) - distanceM(a, b);
    if (d < bestD) {
      bestD = d;
      best = i + 1;
    }
  }
  return best;
}

export function movePoint(route: Route, index: number, lat: number, lon: number): Route {
  clampIndex(route, index);
  if (!isValidLatLon(lat, lon)) throw new RangeError("position outside WGS-84 range");
  return route.map((p, i) => (i === index ? { ...p, lat, lon } : p));
}

export function setAltitude(route: Route, index: number, altAmslM: number): Route {
  clampIndex(route, index);
  if (!Number.isFinite(altAmslM)) throw new RangeError("altitude must be a number");
  return route.map((p, i) => (i === index ? { ...p, alt_amsl: altAmslM } : p));
}

export function removePoint(route: Route, index: number): Route {
  clampIndex(route, index);
  return route.filter((_, i) => i !== index);
}

export function legs(route: Route): Leg[] {
  const out: Leg[] = [];
  for (let i = 0; i + 1 < route.length; i++) {
    out.push({
      from: i,
      to: i + 1,
      horizontalM: distanceM(route[i], route[i + 1]),
      climbM: route[i + 1].alt_amsl - route[i].alt_amsl,
    });
  }
  return out;
}

/** Role of a point in the mission mapping M = {T(dp_1), W(dp_2..n-1), L(dp_n)}. */
export function pointRole(route: Route, index: number): "start" | "waypoint" | "destination" {
  if (index === 0) return "start";
  if (index === route.length - 1) return "destination";
  return "waypoint";
}

export function pointLabel(route: Route, index: number): string {
  return `point ${index + 1} (${pointRole(route, index)})`;
}

/** Everything that stops the route from being saved, each tied to its point (the GCS's rules). */
export function validateRoute(route: Route, limits: RouteLimits = DEFAULT_ROUTE_LIMITS): RouteIssue[] {
  const issues: RouteIssue[] = [];
  if (route.length < 2) {
    issues.push({ index: null, message: "place at least a start and a destination point" });
  }
  if (route.length > limits.maxPoints) {
    issues.push({ index: null, message: `a route has at most ${limits.maxPoints} points` });
  }
  const startAlt = route[0]?.alt_amsl ?? 0;
  route.forEach((p, i) => {
    if (!isValidLatLon(p.lat, p.lon)) {
      issues.push({ index: i, message: "position outside WGS-84 range" });
    }
    if (!Number.isFinite(p.alt_amsl) || p.alt_amsl < limits.altAmslMinM || p.alt_amsl > limits.altAmslMaxM) {
      issues.push({
        index: i,
        message: `altitude must be between ${limits.altAmslMinM} and ${limits.altAmslMaxM} m AMSL`,
      });
    } else if (p.alt_amsl - startAlt > limits.maxHeightAboveStartM) {
      issues.push({
        index: i,
        message: `${(p.alt_amsl - startAlt).toFixed(1)} m above the start; the limit is ${limits.maxHeightAboveStartM} m`,
      });
    }
    if (i > 0 && distance3dM(route[i - 1], p) < limits.minPointSpacingM) {
      issues.push({ index: i, message: `closer than ${limits.minPointSpacingM} m to point ${i}` });
    }
  });
  return issues;
}
