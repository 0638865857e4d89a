import { describe, expect, it } from "vitest";
import type { Assignment, DispatchPlan, QueuedParcel } from "../src/api/types";
import {
  applyRequest,
  countOf,
  createdDeliveries,
  explain,
  fmtAge,
  fmtPriority,
  padCreate,
  parcelLoad,
  planView,
  routeSummary,
} from "../src/lib/dispatch";

const HOME = { lat: 36.3831, lon: 127.3663, alt_amsl: 72 };
const PAD = { lat: 36.3867, lon: 127.3663, alt_amsl: 80 };

function assignment(over: Partial<Assignment> = {}): Assignment {
  return {
    parcel_id: 1,
    tracking_code: "SD-AAA",
    vehicle_id: 7,
    vehicle_name: "hexa-7",
    pad_id: 3,
    points: [HOME, { ...HOME, alt_amsl: 110 }, { ...PAD, alt_amsl: 110 }, PAD],
    distance_m: 400.4,
    round_trip_s: 138,
    usable_s: 1008,
    why: "hexa-7: nearest free vehicle of 3 able (400 m from its home pad to Clinic roof; round trip 2.3 min of 16.8 min usable; carries 5 kg)",
    ...over,
  };
}

function queued(id: number, code: string, weight: number, pad: string): QueuedParcel {
  const at = "2026-12-24T06:00:00Z";
  return {
    parcel: {
      id,
      tracking_code: code,
      weight_kg: weight,
      priority: 0,
      destination_pad_id: 3,
      status: "registered",
      created_at: at,
      updated_at: at,
      status_changed_at: at,
      description: "",
      recipient_name: "Ji-woo Park",
      recipient_phone: "+82 10 1234 5678",
      recipient_address: "roof",
      sender_name: "",
      sender_phone: "",
      length_m: null,
      width_m: null,
      height_m: null,
    },
    pad: { id: 3, name: pad, position: PAD, has_marker: true, created_at: at },
  };
}

describe("fmtAge", () => {
  const created = "2026-12-24T06:00:00Z";
  const at = (minutes: number) => Date.parse(created) + minutes * 60_000;

  it("reads minutes, hours and days as an operator says them", () => {
    expect(fmtAge(created, at(0.5))).toBe("just now");
    expect(fmtAge(created, at(12))).toBe("12 min");
    expect(fmtAge(created, at(185))).toBe("3 h 05 min");
    expect(fmtAge(created, at(52 * 60 + 7))).toBe("2 d 4 h");
  });

  it("never shows a negative age (a clock ahead of the ground station's) or garbage", () => {
    expect(fmtAge(created, at(-3))).toBe("just now");
    expect(fmtAge("not a date", at(3))).toBe("—");
  });
});

describe("fmtPriority and countOf", () => {
  it("signs positive priorities", () => {
    expect([5, 0, -3].map(fmtPriority)).toEqual(["+5", "0", "-3"]);
  });

  it("says one or many", () => {
    expect(countOf(1, "delivery", "deliveries")).toBe("1 delivery");
    expect(countOf(3, "delivery", "deliveries")).toBe("3 deliveries");
  });
});

describe("explain", () => {
  it("drops the vehicle's name and splits the reason from its figures", () => {
    expect(explain(assignment())).toEqual({
      headline: "nearest free vehicle of 3 able",
      details: ["400 m from its home pad to Clinic roof", "round trip 2.3 min of 16.8 min usable", "carries 5 kg"],
    });
  });

  it("shows any other wording whole", () => {
    expect(explain(assignment({ why: "chosen by hand" }))).toEqual({ headline: "chosen by hand", details: [] });
    expect(explain(assignment({ why: "hexa-9: other vehicle (x)" }))).toEqual({
      headline: "hexa-9: other vehicle",
      details: ["x"],
    });
  });
});

describe("routeSummary", () => {
  it("gives the distance, the cruise altitude and the round trip against the usable time", () => {
    expect(routeSummary(assignment())).toBe("400 m at 110 m AMSL · round trip 2:18 of 16:48 usable");
  });

  it("leaves out the cruise altitude of a route without a cruise leg", () => {
    expect(routeSummary(assignment({ points: [HOME, PAD], distance_m: 1520 }))).toBe(
      "1.52 km · round trip 2:18 of 16:48 usable",
    );
  });
});

describe("planView", () => {
  const queue = [queued(1, "SD-AAA", 1.5, "Clinic roof"), queued(2, "SD-BBB", 4.8, "Clinic roof")];
  const plan: DispatchPlan = {
    assignments: [assignment()],
    unplaced: [
      { parcel_id: 2, tracking_code: "SD-BBB", why: "4.8 kg is more than any available vehicle carries" },
      { parcel_id: 4, tracking_code: "SD-DDD", why: "no vehicle is available (2 in maintenance)" },
      { parcel_id: 5, tracking_code: "SD-EEE", why: "4.8 kg is more than any available vehicle carries" },
    ],
  };

  it("joins each proposed parcel with its weight and pad from the queue", () => {
    const view = planView(plan, queue);
    expect(view.placed).toHaveLength(1);
    expect(view.placed[0].parcel).toEqual({ id: 1, trackingCode: "SD-AAA", weightKg: 1.5, padName: "Clinic roof" });
    expect(view.placed[0].assignment.vehicle_id).toBe(7);
  });

  it("groups the parcels left over by reason, in the planner's order; one gone from the queue keeps its code", () => {
    const view = planView(plan, queue);
    expect(view.unplaced.map((g) => [g.why, g.parcels.map((p) => p.trackingCode)])).toEqual([
      ["4.8 kg is more than any available vehicle carries", ["SD-BBB", "SD-EEE"]],
      ["no vehicle is available (2 in maintenance)", ["SD-DDD"]],
    ]);
    expect(view.unplaced[1].parcels[0]).toEqual({ id: 4, trackingCode: "SD-DDD", weightKg: null, padName: "—" });
    expect(view.unplacedCount).toBe(3);
    expect(parcelLoad(view.unplaced[0].parcels[0])).toBe("4.8 kg → Clinic roof");
    expect(parcelLoad(view.unplaced[1].parcels[0])).toBe("— kg → —");
  });
});

describe("applyRequest", () => {
  const plan: DispatchPlan = {
    assignments: [
      assignment(),
      assignment({ parcel_id: 2, tracking_code: "SD-BBB", vehicle_id: 8 }),
      assignment({ parcel_id: 3, tracking_code: "SD-CCC", vehicle_id: 9 }),
    ],
    unplaced: [{ parcel_id: 4, tracking_code: "SD-DDD", why: "no vehicle is available" }],
  };

  it("sends the proposal's pairs as shown, in its order", () => {
    expect(applyRequest(plan, new Set())).toEqual({
      assignments: [
        { parcel_id: 1, vehicle_id: 7 },
        { parcel_id: 2, vehicle_id: 8 },
        { parcel_id: 3, vehicle_id: 9 },
      ],
    });
  });

  it("leaves out the parcels the operator unticked, and is null when none is left", () => {
    expect(applyRequest(plan, new Set([2]))?.assignments).toEqual([
      { parcel_id: 1, vehicle_id: 7 },
      { parcel_id: 3, vehicle_id: 9 },
    ]);
    expect(applyRequest(plan, new Set([1, 2, 3]))).toBeNull();
    expect(applyRequest({ assignments: [], unplaced: plan.unplaced }, new Set())).toBeNull();
  });
});

describe("createdDeliveries", () => {
  it("pairs each new delivery id with the parcel and vehicle asked for at its place", () => {
    const plan: DispatchPlan = {
      assignments: [assignment(), assignment({ parcel_id: 2, tracking_code: "SD-BBB", vehicle_name: "hexa-8" })],
      unplaced: [],
    };
    const sent = applyRequest(plan, new Set([1]));
    expect(sent).not.toBeNull();
    expect(createdDeliveries([41], sent!, plan)).toEqual([{ id: 41, what: "SD-BBB on hexa-8" }]);
  });
});

describe("padCreate", () => {
  const form = (values: Record<string, string>) => (field: string) => values[field] ?? "";

  it("sends numbers as numbers and the marker as asked", () => {
    const body = padCreate(
      form({ name: " Clinic roof ", "position.lat": "36.3867", "position.lon": "127.3663", "position.alt_amsl": "80" }),
      false,
    );
    expect(body).toEqual({
      name: "Clinic roof",
      position: { lat: 36.3867, lon: 127.3663, alt_amsl: 80 },
      has_marker: false,
    });
  });

  it("sends an empty or unreadable number as null, for the API to name the field", () => {
    const body = padCreate(form({ name: "x", "position.lat": "", "position.lon": "east" }), true);
    expect(body.position).toEqual({ lat: null, lon: null, alt_amsl: null });
  });
});
