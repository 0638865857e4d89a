import { describe, expect, it } from "vitest";
import { legViolations, polygonZone, violatingLegs, zoneTitle } from "../src/lib/zones";

const body = {
  detail: "leg 2 (point 2 (waypoint) → point 3 (destination), outbound) crosses keep-out zone 'helipad' (zone 4): …",
  zone_id: 4,
  leg: 2,
  direction: "outbound",
  violations: [
    { zone_id: 4, zone_name: "helipad", leg: 2, direction: "outbound", message: "leg 2 … outbound" },
    { zone_id: 4, zone_name: "helipad", leg: 2, direction: "return", message: "leg 2 … return" },
    { zone_id: 5, zone_name: "mast", leg: 1, direction: "return", message: "leg 1 … return" },
  ],
};

describe("route violations from the GCS", () => {
  it("reads the violations of a 422 and ignores other bodies", () => {
    expect(legViolations(body).map((v) => [v.leg, v.direction])).toEqual([
      [2, "outbound"],
      [2, "return"],
      [1, "return"],
    ]);
    expect(legViolations({ detail: "parcel 3 does not exist" })).toEqual([]);
    expect(legViolations(null)).toEqual([]);
    expect(legViolations({ violations: [{ leg: "2" }, { leg: 1, message: "ok" }] })).toHaveLength(1);
  });

  it("marks each leg once, out or back, 0-based, within the route", () => {
    expect([...violatingLegs(legViolations(body), 3)].sort()).toEqual([0, 1]);
    // A stale answer about a longer route marks no leg that no longer exists.
    expect([...violatingLegs(legViolations(body), 2)]).toEqual([0]);
  });
});

describe("a drawn zone", () => {
  const corners = [
    { lat: 36.3833, lon: 127.3665 },
    { lat: 36.3833, lon: 127.36695 },
    { lat: 36.38366, lon: 127.36695 },
  ];

  it("becomes the body of POST /api/zones", () => {
    const zone = polygonZone("  depot ", "obstacle", 72, 84, corners);
    expect(zone).toMatchObject({ name: "depot", kind: "obstacle", floor_amsl_m: 72, ceiling_amsl_m: 84 });
    expect(zone.geometry).toEqual({ type: "polygon", vertices: corners });
    expect(zoneTitle({ ...zone, kind: "obstacle" })).toBe("depot (obstacle, 72–84 m AMSL)");
  });

  it("is refused before sending when the GCS would refuse it", () => {
    expect(() => polygonZone("", "keep_out", 0, 100, corners)).toThrow("name");
    expect(() => polygonZone("z", "keep_out", 0, 100, corners.slice(0, 2))).toThrow("at least 3 corners");
    expect(() => polygonZone("z", "keep_out", 100, 100, corners)).toThrow("floor must be below");
  });
});
