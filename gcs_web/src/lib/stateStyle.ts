/** Colour group of an agent state on the map and in panels (one palette everywhere). */

import type { AgentState } from "../generated/contracts";

export type StateGroup = "idle" | "flying" | "landing" | "hold" | "emergency" | "bad";

const GROUP: Record<AgentState, StateGroup> = {
  idle: "idle",
  ready: "idle",
  completed: "idle",
  takeoff: "flying",
  enroute: "flying",
  return_takeoff: "flying",
  returning: "flying",
  approach: "landing",
  precision_landing: "landing",
  position_landing: "landing",
  home_landing: "landing",
  landed: "landing",
  releasing: "landing",
  hold: "hold",
  emergency_landing: "emergency",
  return_home: "emergency",
  aborted: "bad",
  failed: "bad",
};

export function stateGroup(state: string | null | undefined): StateGroup {
  return (state && GROUP[state as AgentState]) || "idle";
}

/** States in which the landing estimate of the marker is worth drawing. */
const LANDING_PHASES: ReadonlySet<string> = new Set<AgentState>(["approach", "precision_landing", "position_landing"]);

export function isLandingPhase(state: string | null | undefined): boolean {
  return !!state && LANDING_PHASES.has(state);
}
