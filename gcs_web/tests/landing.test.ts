import { describe, expect, it } from "vitest";
import { reproject } from "../src/lib/geo";
import { analyseLanding, parseLandingEstimate } from "../src/lib/landing";

const MARKER = { lat: 36.3838644, lon: 127.3672495 };
const at = (n: number, e: number, h: number) => ({
  ts: "2026-01-01T00:00:00Z",
  heightM: h,
  ...reproject(MARKER, n, e),
  truth: null,
});

describe("landing figures (the paper's Figure 7)", () => {
  it("reads the agent's landing_estimate body", () => {
    const e = parseLandingEstimate("2026-01-01T00:00:00Z", {
      height_m: 4.2,
      north_m: 1,
      east_m: 2,
      lat_deg: 36.38,
      lon_deg: 127.36,
      alt_amsl_m: 84,
    });
    expect(e).toEqual({ ts: "2026-01-01T00:00:00Z", heightM: 4.2, lat: 36.38, lon: 127.36, truth: null });
    expect(parseLandingEstimate("t", { height_m: 3 })).toBeNull(); // no position: nothing to plot
  });

  it("takes the mean of the 0–0.5 m estimates as the reference and the RMSE against it", () => {
    const estimates = [at(0.3, 0, 10), at(0, 0.4, 5), at(0.1, 0, 0.4), at(-0.1, 0, 0.2)];
    const a = analyseLanding(estimates);
    expect(a.referenceCount).toBe(2);
    expect(a.reference!.lat).toBeCloseTo(MARKER.lat, 9);
    expect(a.points.map((p) => p.heightM)).toEqual([0.2, 0.4, 5, 10]);
    const errors = a.points.map((p) => p.errorM);
    for (const [i, v] of [0.1, 0.1, 0.4, 0.3].entries()) expect(errors[i]).toBeCloseTo(v, 3);
    expect(a.rmseM).toBeCloseTo(Math.sqrt((0.01 + 0.01 + 0.16 + 0.09) / 4), 3);
    expect(a.rmseTruthM).toBeNull();
  });

  it("reports the error against the surveyed marker too", () => {
    const a = analyseLanding([at(0.5, 0, 3), at(0, 0, 0.3)], MARKER);
    expect(a.points[0].truthErrorM).toBeCloseTo(0, 3);
    expect(a.points[1].truthErrorM).toBeCloseTo(0.5, 3);
    expect(a.rmseTruthM).toBeCloseTo(Math.sqrt(0.25 / 2), 3);
  });

  it("without low estimates there is no reference", () => {
    const a = analyseLanding([at(1, 1, 8)]);
    expect(a.reference).toBeNull();
    expect(a.points).toEqual([]);
  });
});
