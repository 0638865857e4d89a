/**
 * Which commands an operator may send in a given agent state, and how a command's
 * real result (skydrop_contracts.enums.CommandStatus) is shown.
 */

import {
  type AgentState,
  AirborneStateValues,
  type CommandAction,
  type CommandStatus,
  type EndedDeliveryStatus,
  EndedDeliveryStatusValues,
  type Role,
  TerminalStateValues,
} from "../generated/contracts";

/** Agent states in which the vehicle is (or may be) in the air: the agent flies it, or holds. */
export const AIRBORNE_STATES: ReadonlySet<string> = new Set<AgentState>([...AirborneStateValues, "hold"]);

/** States that end a delivery: nothing more to command. */
export const FINAL_STATES: ReadonlySet<string> = new Set<AgentState>(TerminalStateValues);

/** Delivery statuses that are final (a delivery's status, not its agent's state). */
export const ENDED_DELIVERIES: ReadonlySet<string> = new Set<EndedDeliveryStatus>(EndedDeliveryStatusValues);

export const ACTION_LABEL: Record<CommandAction, string> = {
  start: "Start delivery",
  hold: "Hold",
  resume: "Resume",
  land: "Land now",
  return_home: "Return home",
  abort: "Abort",
};

/** Keyboard shortcuts; each still opens the confirmation. */
export const ACTION_KEY: Record<CommandAction, string> = {
  start: "s",
  hold: "h",
  resume: "r",
  land: "l",
  return_home: "b",
  abort: "x",
};

export function isAirborne(state: string | null | undefined): boolean {
  return !!state && AIRBORNE_STATES.has(state);
}

/** Why `action` cannot be sent now, or null when it can. */
export function commandBlocker(
  action: CommandAction,
  role: Role,
  agentState: string | null,
  online: boolean,
  deliveryStatus: string,
): string | null {
  if (role === "viewer") return "viewers cannot send commands";
  if (!online) return "the vehicle is not connected";
  const state = agentState ?? "idle";
  switch (action) {
    case "start":
      if (deliveryStatus !== "planned") return "only a planned delivery can be started";
      return state === "idle" || state === "ready" ? null : `the vehicle is busy (${state})`;
    case "hold":
      if (state === "hold") return "already holding";
      return isAirborne(state) ? null : "the vehicle is not airborne";
    case "resume":
      return state === "hold" ? null : "only a holding vehicle can resume";
    case "land":
      if (state === "emergency_landing") return "already landing";
      return isAirborne(state) ? null : "the vehicle is not airborne";
    case "return_home":
      if (state === "return_home" || state === "returning" || state === "home_landing") {
        return "already returning";
      }
      return isAirborne(state) || state === "landed" || state === "releasing"
        ? null
        : "the vehicle is not out on a delivery";
    case "abort":
      if (FINAL_STATES.has(state)) return "the delivery has ended";
      return state === "idle" && deliveryStatus === "planned" ? "nothing to abort yet" : null;
  }
}

export interface CommandView {
  text: string;
  tone: "pending" | "ok" | "bad";
}

export function commandView(action: CommandAction, status: CommandStatus, message?: string | null): CommandView {
  const label = ACTION_LABEL[action];
  switch (status) {
    case "pending":
      return { text: `${label}: sent, waiting for the vehicle…`, tone: "pending" };
    case "succeeded":
      return { text: `${label}: done${message ? ` — ${message}` : ""}`, tone: "ok" };
    case "failed":
      return { text: `${label}: FAILED${message ? ` — ${message}` : ""}`, tone: "bad" };
    case "timed_out":
      return { text: `${label}: no answer from the vehicle (timed out)`, tone: "bad" };
  }
}
