import { describe, expect, it } from "vitest";
import {
  DASH,
  fmtAltitude,
  fmtDistance,
  fmtDuration,
  fmtHeading,
  fmtLatLon,
  fmtNumber,
  fmtPercent,
  humanize,
} from "../src/lib/format";

describe("formatting", () => {
  it("shows a dash for missing or non-finite values", () => {
    for (const v of [null, undefined, Number.NaN, Infinity]) {
      expect(fmtNumber(v)).toBe(DASH);
      expect(fmtDistance(v)).toBe(DASH);
      expect(fmtHeading(v)).toBe(DASH);
      expect(fmtDuration(v)).toBe(DASH);
    }
  });

  it("never shows a negative zero", () => {
    expect(fmtNumber(-0.04, 1, "m/s")).toBe("0.0 m/s");
    expect(fmtAltitude(-0.01)).toBe("0.0 m");
  });

  it("switches metres to kilometres", () => {
    expect(fmtDistance(999.4)).toBe("999 m");
    expect(fmtDistance(1234)).toBe("1.23 km");
  });

  it("headings are 000..359 degrees", () => {
    expect(fmtHeading(0)).toBe("000°");
    expect(fmtHeading(-Math.PI / 2)).toBe("270°");
    expect(fmtHeading(2 * Math.PI - 0.001)).toBe("000°");
    expect(fmtHeading(Math.PI / 4)).toBe("045°");
  });

  it("durations as m:ss and h:mm:ss", () => {
    expect(fmtDuration(65.4)).toBe("1:05");
    expect(fmtDuration(3725)).toBe("1:02:05");
    expect(fmtDuration(-1)).toBe(DASH);
  });

  it("coordinates with hemispheres, percentages and enum names", () => {
    expect(fmtLatLon(-33.8688, 151.2093)).toBe("33.868800° S  151.209300° E");
    expect(fmtPercent(87.6)).toBe("88 %");
    expect(humanize("precision_landing")).toBe("Precision landing");
  });
});
