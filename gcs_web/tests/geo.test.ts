import { describe, expect, it } from "vitest";
import { distance3dM, distanceM, project, reproject } from "../src/lib/geo";

const HOME = { lat: 47.397742, lon: 8.545594 };

describe("PX4 projection port", () => {
  it("round-trips north/east offsets to the millimetre", () => {
    const p = reproject(HOME, 1234.5, -678.9);
    const back = project(HOME, p);
    expect(back.north).toBeCloseTo(1234.5, 3);
    expect(back.east).toBeCloseTo(-678.9, 3);
  });

  it("matches skydrop_contracts.geo.distance_m for a known pair", () => {
    // Value from skydrop_contracts.geo.distance_m(GeoPoint(47.397742, 8.545594), GeoPoint(47.398742, 8.546594)).
    expect(distanceM(HOME, { lat: 47.398742, lon: 8.546594 })).toBeCloseTo(134.27411, 3);
  });

  it("3-D distance adds the altitude change", () => {
    const a = { ...HOME, alt_amsl: 500 };
    const b = { ...reproject(HOME, 30, 40), alt_amsl: 500 + 120 };
    expect(distance3dM(a, b)).toBeCloseTo(130, 3);
  });
});
