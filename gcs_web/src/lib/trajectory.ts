/**
 * A flown track in a local East-North-Up frame about the start, and the orthographic
 * projection the 3-D trajectory view (the paper's Figure 9) draws it with.
 */

import type { GeoPoint, LatLon } from "../generated/contracts";
import { project } from "./geo";

export interface Enu {
  e: number;
  n: number;
  u: number;
}

export function toEnu(origin: GeoPoint, points: readonly (LatLon & { alt_amsl: number })[]): Enu[] {
  return points.map((p) => {
    const { north, east } = project(origin, p);
    return { e: east, n: north, u: p.alt_amsl - origin.alt_amsl };
  });
}

export interface View {
  /** Rotation about the vertical axis, rad (0: looking north). */
  yaw: number;
  /** Elevation of the eye above the horizon, rad. */
  pitch: number;
}

/** Screen coordinates (x right, y up, depth towards the eye) of an ENU point. */
export function projectEnu(p: Enu, view: View): { x: number; y: number; depth: number } {
  const cy = Math.cos(view.yaw);
  const sy = Math.sin(view.yaw);
  // Rotate the ground plane so the view direction is +N, then tilt about the x axis.
  const x = p.e * cy - p.n * sy;
  const forward = p.e * sy + p.n * cy;
  const cp = Math.cos(view.pitch);
  const sp = Math.sin(view.pitch);
  return { x, y: p.u * cp + forward * sp, depth: -forward * cp + p.u * sp };
}

export interface Extent {
  min: Enu;
  max: Enu;
}

export function extent(points: readonly Enu[]): Extent | null {
  if (!points.length) return null;
  const min = { e: Infinity, n: Infinity, u: Infinity };
  const max = { e: -Infinity, n: -Infinity, u: -Infinity };
  for (const p of points) {
    min.e = Math.min(min.e, p.e);
    min.n = Math.min(min.n, p.n);
    min.u = Math.min(min.u, p.u);
    max.e = Math.max(max.e, p.e);
    max.n = Math.max(max.n, p.n);
    max.u = Math.max(max.u, p.u);
  }
  return { min, max };
}

/** Position along the track at time `t` (ms epoch), linearly interpolated. */
export function interpolateTrack<T extends { ts: string; lat: number; lon: number; alt_amsl: number }>(
  track: readonly T[],
  t: number,
): { lat: number; lon: number; alt_amsl: number; index: number } | null {
  if (!track.length) return null;
  const times = track.map((p) => Date.parse(p.ts));
  if (t <= times[0]) return { ...pick(track[0]), index: 0 };
  const last = track.length - 1;
  if (t >= times[last]) return { ...pick(track[last]), index: last };
  let lo = 0;
  let hi = last;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (times[mid] <= t) lo = mid;
    else hi = mid;
  }
  const f = (t - times[lo]) / (times[hi] - times[lo] || 1);
  const a = track[lo];
  const b = track[hi];
  return {
    lat: a.lat + (b.lat - a.lat) * f,
    lon: a.lon + (b.lon - a.lon) * f,
    alt_amsl: a.alt_amsl + (b.alt_amsl - a.alt_amsl) * f,
    index: lo,
  };
}

function pick(p: { lat: number; lon: number; alt_amsl: number }) {
  return { lat: p.lat, lon: p.lon, alt_amsl: p.alt_amsl };
}
