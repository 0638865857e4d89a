/**
 * WGS-84 helpers, a port of skydrop_contracts/geo.py: PX4's azimuthal equidistant
 * projection (lib/geo MapProjection), so distances shown here match the agent's.
 * Latitude/longitude in degrees, altitudes AMSL in metres, bearings in radians from north.
 */

import type { GeoPoint, LatLon } from "../generated/contracts";

export const EARTH_RADIUS_M = 6_371_000;

const RAD = Math.PI / 180;

/** North/east offset (m) of `p` from the reference `ref`. */
export function project(ref: LatLon, p: LatLon): { north: number; east: number } {
  const refLat = ref.lat * RAD;
  const refLon = ref.lon * RAD;
  const lat = p.lat * RAD;
  const lon = p.lon * RAD;
  const sinRef = Math.sin(refLat);
  const cosRef = Math.cos(refLat);
  const sinLat = Math.sin(lat);
  const cosLat = Math.cos(lat);
  const cosDLon = Math.cos(lon - refLon);
  const arg = Math.min(1, Math.max(-1, sinRef * sinLat + cosRef * cosLat * cosDLon));
  const c = Math.acos(arg);
  const k = Math.abs(c) < 1e-12 ? 1 : c / Math.sin(c);
  return {
    north: k * (cosRef * sinLat - sinRef * cosLat * cosDLon) * EARTH_RADIUS_M,
    east: k * cosLat * Math.sin(lon - refLon) * EARTH_RADIUS_M,
  };
}

/** Latitude/longitude of the point `north`/`east` metres from `ref`. */
export function reproject(ref: LatLon, north: number, east: number): LatLon {
  const refLat = ref.lat * RAD;
  const refLon = ref.lon * RAD;
  const x = north / EARTH_RADIUS_M;
  const y = east / EARTH_RADIUS_M;
  const c = Math.hypot(x, y);
  if (c < 1e-15) return { lat: ref.lat, lon: ref.lon };
  const sinC = Math.sin(c);
  const cosC = Math.cos(c);
  const sinRef = Math.sin(refLat);
  const cosRef = Math.cos(refLat);
  const lat = Math.asin(cosC * sinRef + (x * sinC * cosRef) / c);
  const lon = refLon + Math.atan2(y * sinC, c * cosRef * cosC - x * sinRef * sinC);
  return { lat: lat / RAD, lon: lon / RAD };
}

/** Horizontal distance between two points, metres. */
export function distanceM(a: LatLon, b: LatLon): number {
  const { north, east } = project(a, b);
  return Math.hypot(north, east);
}

/** Straight-line distance including the altitude change, metres. */
export function distance3dM(a: GeoPoint, b: GeoPoint): number {
  return Math.hypot(distanceM(a, b), b.alt_amsl - a.alt_amsl);
}

export function isValidLatLon(lat: number, lon: number): boolean {
  return Number.isFinite(lat) && Number.isFinite(lon) && Math.abs(lat) <= 90 && Math.abs(lon) <= 180;
}
