import { describe, expect, it } from "vitest";
import { reproject } from "../src/lib/geo";
import {
  addPoint,
  DEFAULT_ROUTE_LIMITS,
  insertionIndex,
  legs,
  movePoint,
  pointRole,
  type Route,
  removePoint,
  setAltitude,
  validateRoute,
} from "../src/lib/route";

const HOME = { lat: 47.397742, lon: 8.545594 };
const at = (n: number, e: number, alt = 520) => ({ ...reproject(HOME, n, e), alt_amsl: alt });

describe("route editing", () => {
  it("appends points as the new destination and keeps the old route untouched", () => {
    const r0: Route = [];
    const r1 = addPoint(r0, at(0, 0));
    const r2 = addPoint(r1, at(100, 0));
    expect(r0).toHaveLength(0);
    expect(r1).toHaveLength(1);
    expect(r2).toHaveLength(2);
    expect(pointRole(r2, 0)).toBe("start");
    expect(pointRole(r2, 1)).toBe("destination");
  });

  it("inserts a click near a leg between that leg's ends", () => {
    const r = [at(0, 0), at(100, 0), at(100, 100)];
    expect(insertionIndex(r, ...latlon(at(50, 2)))).toBe(1);
    expect(insertionIndex(r, ...latlon(at(98, 50)))).toBe(2);
  });

  it("moves, re-heights and deletes one point only", () => {
    const r = [at(0, 0), at(100, 0), at(200, 0)];
    const moved = movePoint(r, 1, 47.4, 8.55);
    expect(moved[1]).toMatchObject({ lat: 47.4, lon: 8.55, alt_amsl: 520 });
    expect(moved[0]).toBe(r[0]);
    expect(setAltitude(r, 2, 540)[2].alt_amsl).toBe(540);
    expect(removePoint(r, 1)).toEqual([r[0], r[2]]);
  });

  it("refuses impossible edits", () => {
    const r = [at(0, 0)];
    expect(() => movePoint(r, 3, 0, 0)).toThrow(RangeError);
    expect(() => movePoint(r, 0, 95, 0)).toThrow(/WGS-84/);
    expect(() => setAltitude(r, 0, Number.NaN)).toThrow(/number/);
    expect(() => addPoint(r, at(1, 1), undefined, 1)).toThrow(/at most 1/);
  });

  it("measures legs and the total", () => {
    const r = [at(0, 0, 500), at(300, 0, 530), at(300, 400, 520)];
    const ls = legs(r);
    expect(ls).toHaveLength(2);
    expect(ls[0].horizontalM).toBeCloseTo(300, 1);
    expect(ls[0].climbM).toBe(30);
    expect(ls[1].climbM).toBe(-10);
    expect(ls[1].horizontalM).toBeCloseTo(400, 1);
  });
});

describe("route validation (the GCS's rules)", () => {
  it("a valid route has no issues", () => {
    expect(validateRoute([at(0, 0), at(100, 0), at(200, 50, 560)])).toEqual([]);
  });

  it("needs a start and a destination", () => {
    expect(validateRoute([at(0, 0)])).toEqual([{ index: null, message: expect.stringContaining("start") }]);
  });

  it("ties each issue to its point", () => {
    const issues = validateRoute([at(0, 0, 500), at(0.2, 0, 500), at(100, 0, 700), at(200, 0, 9000)]);
    expect(issues.map((i) => i.index)).toEqual([1, 2, 3]);
    expect(issues[0].message).toMatch(/closer than 1 m/);
    expect(issues[1].message).toMatch(/200.0 m above the start; the limit is 120/);
    expect(issues[2].message).toMatch(/between -450 and 5000/);
  });

  it("honours the server's limits", () => {
    const limits = { ...DEFAULT_ROUTE_LIMITS, maxHeightAboveStartM: 10 };
    expect(validateRoute([at(0, 0, 500), at(100, 0, 515)], limits)).toHaveLength(1);
  });
});

function latlon(p: { lat: number; lon: number }): [number, number] {
  return [p.lat, p.lon];
}
