import { describe, expect, it } from "vitest";
import { commandBlocker, commandView, ENDED_DELIVERIES, FINAL_STATES, isAirborne } from "../src/lib/commands";

describe("which commands are allowed", () => {
  it("viewers never act, whatever the state", () => {
    for (const action of ["start", "hold", "resume", "land", "return_home", "abort"] as const) {
      expect(commandBlocker(action, "viewer", "enroute", true, "in_flight")).toMatch(/viewers/);
    }
  });

  it("nothing goes to a vehicle that is not connected", () => {
    expect(commandBlocker("hold", "operator", "enroute", false, "in_flight")).toMatch(/not connected/);
  });

  it("start needs a planned delivery and an idle vehicle", () => {
    expect(commandBlocker("start", "operator", "idle", true, "planned")).toBeNull();
    expect(commandBlocker("start", "operator", "ready", true, "planned")).toBeNull();
    expect(commandBlocker("start", "operator", "enroute", true, "planned")).toMatch(/busy/);
    expect(commandBlocker("start", "operator", "idle", true, "completed")).toMatch(/planned/);
  });

  it("hold only in the air and not twice; resume only from hold", () => {
    expect(commandBlocker("hold", "operator", "enroute", true, "in_flight")).toBeNull();
    expect(commandBlocker("hold", "operator", "hold", true, "in_flight")).toMatch(/already/);
    expect(commandBlocker("hold", "operator", "landed", true, "in_flight")).toMatch(/not airborne/);
    expect(commandBlocker("resume", "operator", "hold", true, "in_flight")).toBeNull();
    expect(commandBlocker("resume", "admin", "enroute", true, "in_flight")).toMatch(/holding/);
  });

  it("land, return home and abort", () => {
    expect(commandBlocker("land", "operator", "approach", true, "in_flight")).toBeNull();
    expect(commandBlocker("land", "operator", "emergency_landing", true, "in_flight")).toMatch(/already/);
    expect(commandBlocker("return_home", "operator", "landed", true, "in_flight")).toBeNull();
    expect(commandBlocker("return_home", "operator", "returning", true, "returning")).toMatch(/already/);
    expect(commandBlocker("abort", "operator", "enroute", true, "in_flight")).toBeNull();
    expect(commandBlocker("abort", "operator", "completed", true, "completed")).toMatch(/ended/);
  });

  it("knows the airborne states", () => {
    expect(isAirborne("takeoff")).toBe(true);
    expect(isAirborne("hold")).toBe(true);
    expect(isAirborne("landed")).toBe(false);
    expect(isAirborne(null)).toBe(false);
  });
});

describe("command result display", () => {
  it("shows the real outcome", () => {
    expect(commandView("hold", "pending")).toEqual({ text: "Hold: sent, waiting for the vehicle…", tone: "pending" });
    expect(commandView("hold", "succeeded", "holding at 32 m")).toEqual({
      text: "Hold: done — holding at 32 m",
      tone: "ok",
    });
    expect(commandView("land", "failed", "not armed").tone).toBe("bad");
    expect(commandView("abort", "timed_out").text).toMatch(/timed out/);
  });
});

describe("what has ended", () => {
  it("a delivery's final statuses include coming back with the parcel and a cancellation", () => {
    for (const status of ["completed", "returned", "aborted", "failed", "cancelled"]) {
      expect(ENDED_DELIVERIES.has(status)).toBe(true);
    }
    for (const status of ["planned", "starting", "in_flight", "returning"]) {
      expect(ENDED_DELIVERIES.has(status)).toBe(false);
    }
  });

  it("an agent's final states are agent states, not delivery statuses", () => {
    expect(FINAL_STATES.has("completed")).toBe(true);
    expect(FINAL_STATES.has("returned")).toBe(false);
    expect(FINAL_STATES.has("returning")).toBe(false);
  });
});
