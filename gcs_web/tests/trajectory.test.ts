import { describe, expect, it } from "vitest";
import { reproject } from "../src/lib/geo";
import { extent, interpolateTrack, projectEnu, toEnu } from "../src/lib/trajectory";

const HOME = { lat: 36.3831, lon: 127.3663, alt_amsl: 72 };

describe("3-D trajectory", () => {
  it("puts the track in East-North-Up metres about the start", () => {
    const p = { ...reproject(HOME, 30, -40), alt_amsl: 102 };
    const [enu] = toEnu(HOME, [p]);
    expect(enu.e).toBeCloseTo(-40, 3);
    expect(enu.n).toBeCloseTo(30, 3);
    expect(enu.u).toBe(30);
    expect(extent([enu, { e: 0, n: 0, u: 0 }])).toEqual({
      min: { e: enu.e, n: 0, u: 0 },
      max: { e: 0, n: enu.n, u: 30 },
    });
  });

  it("looking north from the horizon: east is right, up is up; turning 90° brings north to the right", () => {
    const level = { yaw: 0, pitch: 0 };
    expect(projectEnu({ e: 5, n: 0, u: 2 }, level)).toMatchObject({ x: 5, y: 2 });
    const turned = projectEnu({ e: 0, n: 5, u: 0 }, { yaw: -Math.PI / 2, pitch: 0 });
    expect(turned.x).toBeCloseTo(5, 9);
  });

  it("interpolates the replay position between samples", () => {
    const track = [
      { ts: "2026-01-01T00:00:00Z", lat: 0, lon: 0, alt_amsl: 10 },
      { ts: "2026-01-01T00:00:10Z", lat: 1, lon: 2, alt_amsl: 30 },
    ];
    expect(interpolateTrack(track, Date.parse("2026-01-01T00:00:05Z"))).toEqual({
      lat: 0.5,
      lon: 1,
      alt_amsl: 20,
      index: 0,
    });
    expect(interpolateTrack(track, 0)).toMatchObject({ lat: 0, index: 0 });
    expect(interpolateTrack(track, Date.parse("2027-01-01T00:00:00Z"))).toMatchObject({ lat: 1, index: 1 });
    expect(interpolateTrack([], 0)).toBeNull();
  });
});
