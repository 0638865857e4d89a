import { describe, expect, it } from "vitest";
import { percentile, SampleWindow } from "../src/lib/stats";

describe("percentiles", () => {
  it("nearest rank", () => {
    const v = Array.from({ length: 100 }, (_, i) => i + 1);
    expect(percentile(v, 95)).toBe(95);
    expect(percentile(v, 50)).toBe(50);
    expect(percentile(v, 100)).toBe(100);
    expect(percentile([7], 95)).toBe(7);
    expect(percentile([], 95)).toBeNull();
  });

  it("the window keeps only the newest samples", () => {
    const w = new SampleWindow(3);
    for (const x of [1, 2, 3, 4, 5]) w.push(x);
    expect(w.values()).toEqual([3, 4, 5]);
    w.push(6);
    expect(w.values()).toEqual([4, 5, 6]);
    expect(w.count).toBe(6);
  });
});
