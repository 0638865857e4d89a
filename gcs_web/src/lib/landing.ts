/**
 * The landing figures of the paper, from a delivery's `landing_estimate` events.
 *
 * Figure 7: the marker position estimated during the descent (from about 10 m) against
 * the mean of the estimates taken between 0 and 0.5 m height, which stands in for the
 * truth; the error of each estimate is plotted against the height it was made at, and
 * the RMSE summarises a flight. Beside it, the error against a known marker position:
 * the event's own `truth` when the simulator supplies one, else the planned destination
 * dp_n (where the marker was surveyed).
 *
 * Event body fields read (drone_agent/vision/landing.py): `lat_deg`/`lon_deg` (or an
 * `estimate` GeoPoint), `height_m`, optionally `truth` (a GeoPoint).
 */

import type { LatLon } from "../generated/contracts";
import { project } from "./geo";

/** Estimates at or below this height form the reference position (the paper's 0–0.5 m). */
export const REFERENCE_MAX_HEIGHT_M = 0.5;

export interface LandingEstimate {
  ts: string;
  heightM: number;
  lat: number;
  lon: number;
  truth: LatLon | null;
}

export interface ErrorPoint {
  heightM: number;
  /** Horizontal error against the reference (mean of low estimates), m. */
  errorM: number;
  /** North/east offset from the reference, m. */
  northM: number;
  eastM: number;
  /** Horizontal error against the true marker, m; null without truth. */
  truthErrorM: number | null;
}

export interface LandingAnalysis {
  reference: LatLon | null;
  points: ErrorPoint[];
  rmseM: number | null;
  rmseTruthM: number | null;
  referenceCount: number;
}

function num(v: unknown): number | null {
  return typeof v === "number" && Number.isFinite(v) ? v : null;
}

function latLon(v: unknown): LatLon | null {
  if (!v || typeof v !== "object") return null;
  const o = v as Record<string, unknown>;
  const lat = num(o.lat) ?? num(o.lat_deg);
  const lon = num(o.lon) ?? num(o.lon_deg);
  return lat !== null && lon !== null ? { lat, lon } : null;
}

export function parseLandingEstimate(ts: string, body: Record<string, unknown>): LandingEstimate | null {
  const est = latLon(body.estimate) ?? latLon(body);
  const heightM = num(body.height_m) ?? num(body.range_m) ?? num(body.rel_height_m);
  if (!est || heightM === null) return null;
  return { ts, heightM, lat: est.lat, lon: est.lon, truth: latLon(body.truth) };
}

function rmse(values: number[]): number | null {
  if (!values.length) return null;
  return Math.sqrt(values.reduce((s, v) => s + v * v, 0) / values.length);
}

/** `known`: the surveyed marker position (dp_n), used where an estimate carries no truth. */
export function analyseLanding(estimates: readonly LandingEstimate[], known: LatLon | null = null): LandingAnalysis {
  const low = estimates.filter((e) => e.heightM <= REFERENCE_MAX_HEIGHT_M);
  if (estimates.length === 0 || low.length === 0) {
    return { reference: null, points: [], rmseM: null, rmseTruthM: null, referenceCount: low.length };
  }
  const reference = {
    lat: low.reduce((s, e) => s + e.lat, 0) / low.length,
    lon: low.reduce((s, e) => s + e.lon, 0) / low.length,
  };
  const points = estimates
    .map((e) => {
      const { north, east } = project(reference, e);
      let truthErrorM: number | null = null;
      const truth = e.truth ?? known;
      if (truth) {
        const t = project(truth, e);
        truthErrorM = Math.hypot(t.north, t.east);
      }
      return { heightM: e.heightM, errorM: Math.hypot(north, east), northM: north, eastM: east, truthErrorM };
    })
    .sort((a, b) => a.heightM - b.heightM);
  const truthErrors = points.map((p) => p.truthErrorM).filter((v): v is number => v !== null);
  return {
    reference,
    points,
    rmseM: rmse(points.map((p) => p.errorM)),
    rmseTruthM: truthErrors.length ? rmse(truthErrors) : null,
    referenceCount: low.length,
  };
}
