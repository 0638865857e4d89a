import { describe, expect, it } from "vitest";
import type { Pad } from "../src/api/types";
import {
  canEditDispatch,
  dispatchCells,
  dispatchChanges,
  dispatchFields,
  isQueued,
  NO_PAD,
  PRIORITY,
  padId,
  padLabel,
  padOptions,
  priorityValue,
  queueNote,
} from "../src/lib/parcels";

function pad(id: number, name: string): Pad {
  return {
    id,
    name,
    position: { lat: 36.38, lon: 127.36, alt_amsl: 80 },
    has_marker: true,
    created_at: "2026-12-24T06:00:00Z",
  };
}

const CLINIC = pad(3, "Clinic roof");
const DEPOT = pad(5, "Depot");
const PADS = new Map([CLINIC, DEPOT].map((p) => [p.id, p]));

describe("padOptions", () => {
  it("puts 'none' first, then the pads in the API's order", () => {
    expect(padOptions([CLINIC, DEPOT])).toEqual([
      { value: NO_PAD, label: "None: not queued for dispatch" },
      { value: "3", label: "Clinic roof" },
      { value: "5", label: "Depot" },
    ]);
  });

  it("keeps a parcel's own pad missing from the list, so a save never drops it", () => {
    expect(padOptions([CLINIC], 9).map((o) => o.value)).toEqual([NO_PAD, "3", "9"]);
    expect(padOptions([CLINIC], 3).map((o) => o.value)).toEqual([NO_PAD, "3"]);
    expect(padOptions([], null)).toHaveLength(1);
  });
});

describe("list cells", () => {
  it("names the pad, or its id when unknown, or a dash without one", () => {
    expect(padLabel(3, PADS)).toBe("Clinic roof");
    expect(padLabel(9, PADS)).toBe("pad #9");
    expect(padLabel(null, PADS)).toBe("—");
  });

  it("shows the priority with its sign", () => {
    expect(dispatchCells({ destination_pad_id: 5, priority: 7 }, PADS)).toEqual({ pad: "Depot", priority: "+7" });
    expect(dispatchCells({ destination_pad_id: null, priority: -3 }, PADS)).toEqual({ pad: "—", priority: "-3" });
    expect(dispatchCells({ destination_pad_id: null, priority: 0 }, PADS).priority).toBe("0");
  });
});

describe("the dispatch queue", () => {
  it("takes registered and returned parcels with a pad", () => {
    expect(isQueued({ status: "registered", destination_pad_id: 3 })).toBe(true);
    expect(isQueued({ status: "returned", destination_pad_id: 3 })).toBe(true);
    expect(isQueued({ status: "registered", destination_pad_id: null })).toBe(false);
    expect(isQueued({ status: "assigned", destination_pad_id: 3 })).toBe(false);
    expect(isQueued({ status: "delivered", destination_pad_id: 3 })).toBe(false);
  });

  it("offers the edit only while dispatch can act on it", () => {
    expect(canEditDispatch("registered")).toBe(true);
    expect(canEditDispatch("returned")).toBe(true);
    expect(canEditDispatch("assigned")).toBe(false);
    expect(canEditDispatch("in_flight")).toBe(false);
    expect(canEditDispatch("cancelled")).toBe(false);
  });

  it("says where dispatch takes a parcel, or that it will not", () => {
    expect(queueNote({ status: "registered", destination_pad_id: 3, priority: 2 }, PADS)).toBe(
      "Queued for dispatch to Clinic roof, priority +2.",
    );
    expect(queueNote({ status: "registered", destination_pad_id: null, priority: 2 }, PADS)).toBe(
      "It has no destination pad and is not queued for dispatch.",
    );
  });
});

describe("request bodies", () => {
  it("reads the pad select", () => {
    expect(padId(NO_PAD)).toBeNull();
    expect(padId("5")).toBe(5);
    expect(padId("x")).toBeNull();
  });

  it("takes an empty priority as the default and sends anything else as typed", () => {
    expect(PRIORITY).toEqual({ min: -100, max: 100, default: 0 });
    expect(priorityValue("")).toBe(0);
    expect(priorityValue("  ")).toBe(0);
    expect(priorityValue("-12")).toBe(-12);
    // Out of range or a fraction goes as typed: the API's refusal names the field.
    expect(priorityValue("101")).toBe(101);
    expect(priorityValue("1.5")).toBe(1.5);
    expect(priorityValue("?")).toBeNull();
  });

  it("builds the registration's dispatch fields", () => {
    expect(dispatchFields("3", "5")).toEqual({ destination_pad_id: 3, priority: 5 });
    expect(dispatchFields(NO_PAD, "")).toEqual({ destination_pad_id: null, priority: 0 });
  });

  it("patches only what changed, a pad taken away as null", () => {
    const parcel = { destination_pad_id: 3, priority: 2 };
    expect(dispatchChanges(parcel, "3", "2")).toEqual({});
    expect(dispatchChanges(parcel, "5", "2")).toEqual({ destination_pad_id: 5 });
    expect(dispatchChanges(parcel, NO_PAD, "9")).toEqual({ destination_pad_id: null, priority: 9 });
    expect(dispatchChanges(parcel, "3", "?")).toEqual({ priority: null });
  });
});
