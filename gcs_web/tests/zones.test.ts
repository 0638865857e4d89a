import { describe, expect, it } from "vitest";
import type { ZoneOut } from "../src/generated/contracts";
import { distanceM, reproject } from "../src/lib/geo";
import {
  activeAt,
  draftOf,
  isoOfLocalInput,
  legViolations,
  localInputValue,
  moveCentre,
  moveVertex,
  polygonZone,
  radiusThrough,
  selfIntersects,
  violatingLegs,
  type ZoneDraft,
  zoneBody,
  zoneTitle,
} from "../src/lib/zones";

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

describe("editing a stored zone", () => {
  const square = [
    { lat: 36.3833, lon: 127.3665 },
    { lat: 36.3833, lon: 127.367 },
    { lat: 36.3837, lon: 127.367 },
    { lat: 36.3837, lon: 127.3665 },
  ] as const;
  const stored: ZoneOut = {
    id: 7,
    name: "school yard",
    reason: "pupils outside",
    kind: "keep_out",
    geometry: { type: "polygon", vertices: [square[0], square[1], square[2], square[3]] },
    floor_amsl_m: 0,
    ceiling_amsl_m: 300,
    active_from: "2030-05-01T08:00:00Z",
    active_until: null,
    created_at: "2030-04-01T00:00:00Z",
    updated_at: "2030-04-01T00:00:00Z",
  };
  const polygon = (d: ZoneDraft) => (d.geometry.type === "polygon" ? d.geometry : null);

  it("starts from the stored fields and gives them back unchanged", () => {
    const draft = draftOf(stored);
    expect(draft).toMatchObject({ name: "school yard", floor: 0, ceiling: 300, activeUntil: "" });
    const body = zoneBody(draft);
    expect(body).toMatchObject({ name: "school yard", reason: "pupils outside", kind: "keep_out" });
    expect(body.geometry).toEqual(stored.geometry);
    expect(body.active_from).toBe("2030-05-01T08:00:00.000Z");
    expect(body.active_until).toBeNull();
  });

  it("moves one corner and leaves the stored zone untouched", () => {
    const draft = draftOf(stored);
    const g = polygon(draft);
    if (!g) throw new Error("a polygon");
    const moved = moveVertex(g, 2, { lat: 36.3839, lon: 127.3672 });
    expect(moved.vertices[2]).toEqual({ lat: 36.3839, lon: 127.3672 });
    expect(moved.vertices.slice(0, 2)).toEqual(g.vertices.slice(0, 2));
    expect(g.vertices[2]).toEqual(square[2]);
    expect(stored.geometry.type === "polygon" && stored.geometry.vertices[2]).toEqual(square[2]);
  });

  it("moves a circle's centre and sets its radius through a dragged edge point", () => {
    const circle = { type: "circle" as const, center: { lat: 36.3833, lon: 127.3665 }, radius_m: 20 };
    const there = reproject(circle.center, 30, 40);
    expect(moveCentre(circle, there)).toEqual({ type: "circle", center: there, radius_m: 20 });
    expect(radiusThrough(circle, there).radius_m).toBeCloseTo(50, 1);
    expect(distanceM(circle.center, there)).toBeCloseTo(50, 1);
  });

  it("refuses crossing edges, a floor above the ceiling, a zero radius and a window ending first", () => {
    const draft = draftOf(stored);
    const bowtie: ZoneDraft = {
      ...draft,
      geometry: { type: "polygon", vertices: [square[0], square[2], square[1], square[3]] },
    };
    expect(() => zoneBody(bowtie)).toThrow("edges cross");
    expect(() => zoneBody({ ...draft, floor: 120, ceiling: 60 })).toThrow("floor must be below");
    expect(() => zoneBody({ ...draft, ceiling: Number.NaN })).toThrow("give the floor and the ceiling");
    const circle = { type: "circle" as const, center: square[0], radius_m: 0 };
    expect(() => zoneBody({ ...draft, geometry: circle })).toThrow("radius above 0");
    expect(() => zoneBody({ ...draft, activeFrom: "2030-05-02T10:00", activeUntil: "2030-05-02T09:00" })).toThrow(
      "must end after it starts",
    );
    expect(() => zoneBody({ ...draft, name: "  " })).toThrow("name");
  });

  it("tells a simple outline from one whose edges cross or touch", () => {
    expect(selfIntersects(square)).toBe(false);
    expect(selfIntersects([square[0], square[2], square[1], square[3]])).toBe(true);
    // A corner on a non-neighbouring edge.
    expect(
      selfIntersects([
        { lat: 0, lon: 0 },
        { lat: 0, lon: 2 },
        { lat: 1, lon: 2 },
        { lat: 0, lon: 1 },
        { lat: 1, lon: 0 },
      ]),
    ).toBe(true);
    expect(selfIntersects([square[0], square[1], square[2]])).toBe(false);
  });

  it("shows the active window in the browser's time and sends it as UTC", () => {
    const local = localInputValue("2030-05-01T08:00:00Z");
    expect(local).toMatch(/^2030-05-0\dT\d\d:00$/);
    expect(isoOfLocalInput(local)).toBe("2030-05-01T08:00:00.000Z");
    expect(localInputValue(null)).toBe("");
    expect(isoOfLocalInput(" ")).toBeNull();
    expect(() => isoOfLocalInput("soon")).toThrow("not a date");
  });
});

describe("the zones in force", () => {
  const at = new Date("2026-05-01T12:00:00Z");
  const zone = (from: string | null, until: string | null) => ({ active_from: from, active_until: until });

  it("are those whose window holds the time, ends included, an open end open", () => {
    expect(activeAt(zone(null, null), at)).toBe(true);
    expect(activeAt(zone("2026-05-01T11:00:00Z", null), at)).toBe(true);
    expect(activeAt(zone(null, "2026-05-01T13:00:00Z"), at)).toBe(true);
    expect(activeAt(zone("2026-05-01T12:00:00Z", "2026-05-01T12:00:00Z"), at)).toBe(true);
  });

  it("leave out a zone not yet in force and one whose window has closed", () => {
    expect(activeAt(zone("2026-05-01T12:00:01Z", null), at)).toBe(false);
    expect(activeAt(zone(null, "2026-05-01T11:59:59Z"), at)).toBe(false);
  });
});
