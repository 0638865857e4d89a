import { describe, expect, it } from "vitest";
import { estimateDelivery, type FlightEnvelope } from "../src/lib/estimate";
import { reproject } from "../src/lib/geo";

const HOME = { lat: 47.397742, lon: 8.545594 };
const at = (n: number, e: number, alt: number) => ({ ...reproject(HOME, n, e), alt_amsl: alt });
const HEXA: FlightEnvelope = {
  flightTimeS: 21 * 60,
  cruiseSpeedMS: 10,
  climbSpeedMS: 2.5,
  descentSpeedMS: 1.5,
  batteryReservePct: 20,
  maxPayloadKg: 5,
  landingAllowanceS: 60,
};

describe("delivery estimate", () => {
  it("times both missions like the GCS: legs, climbs, descents and two landings", () => {
    // 1000 m north climbing 30 m: out 100 s + 12 s, back 100 s + 20 s, plus 2 × 60 s.
    const e = estimateDelivery([at(0, 0, 500), at(1000, 0, 530)], HEXA, 90, 2);
    expect(e.lengthM).toBeCloseTo(1000, 0);
    expect(e.outboundS).toBeCloseTo(172, 0);
    expect(e.returnS).toBeCloseTo(180, 0);
    expect(e.roundTripS).toBeCloseTo(352, 0);
    expect(e.batteryUsedPct).toBeCloseTo((100 * 352) / 1260, 0);
    expect(e.batteryAtEndPct).toBeCloseTo(90 - (100 * 352) / 1260, 0);
    expect(e.problems).toEqual([]);
    expect(e.warnings).toEqual([]);
  });

  it("flags a round trip beyond the flight time after the reserve", () => {
    const e = estimateDelivery([at(0, 0, 500), at(5000, 0, 500)], HEXA, 100, 1);
    expect(e.usableS).toBeCloseTo(1008, 6);
    expect(e.problems).toHaveLength(1);
    expect(e.problems[0]).toMatch(/round trip needs about 18.7 min but the vehicle has 16.8 min/);
  });

  it("flags a parcel heavier than the payload", () => {
    const e = estimateDelivery([at(0, 0, 500), at(100, 0, 500)], HEXA, null, 6.5);
    expect(e.problems).toEqual(["the parcel weighs 6.5 kg; the vehicle carries at most 5 kg"]);
    expect(e.batteryAtEndPct).toBeNull();
  });

  it("warns when the current battery would land below the reserve", () => {
    const e = estimateDelivery([at(0, 0, 500), at(2000, 0, 500)], HEXA, 40, 1);
    expect(e.problems).toEqual([]);
    expect(e.warnings[0]).toMatch(/below the 20 % reserve/);
  });
});
