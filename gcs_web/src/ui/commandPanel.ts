/**
 * The delivery's command controls: Start, and the emergency set Hold / Resume /
 * Land now / Return home / Abort. Each acts only when held (HoldButton) or after a
 * keyboard shortcut plus confirmation, is enabled by the rules in lib/commands, and
 * shows the command's real result as the GCS reports it. Hold sits top left, Abort
 * alone at the bottom: never side by side.
 */

import type { Command } from "../api/types";
import type { CommandAction, CommandStatus, LiveCommand, Role } from "../generated/contracts";
import { ACTION_KEY, ACTION_LABEL, commandBlocker, commandView } from "../lib/commands";
import { fmtClock } from "../lib/format";
import { confirmDialog } from "./dialog";
import { h, setChildren } from "./dom";
import { HoldButton } from "./holdButton";

interface Tracked {
  action: CommandAction;
  status: CommandStatus;
  message: string;
  at: string;
}

/** Hold for longer where a mistake costs more. */
const HOLD_MS: Record<CommandAction, number> = {
  start: 1000,
  hold: 800,
  resume: 1000,
  land: 1200,
  return_home: 1200,
  abort: 1500,
};

const CONSEQUENCE: Record<CommandAction, string> = {
  start: "The vehicle arms and takes off on this route.",
  hold: "The vehicle stops and hovers where it is.",
  resume: "The vehicle continues the delivery from where it held.",
  land: "The vehicle lands at once where it is, wherever that is.",
  return_home: "The vehicle flies back to its home pad with the parcel.",
  abort: "The delivery ends now: the vehicle lands where it is and the delivery is marked aborted.",
};

export class CommandPanel {
  readonly el: HTMLElement;
  private readonly buttons = new Map<CommandAction, HoldButton>();
  private readonly statusEl = h("div", { "aria-label": "Command results", role: "log" });
  private readonly commands = new Map<string, Tracked>();
  private readonly onKey = (e: KeyboardEvent) => this.shortcut(e);

  constructor(
    private readonly vehicleName: string,
    private readonly send: (action: CommandAction) => Promise<Command>,
  ) {
    const button = (action: CommandAction) => {
      const b = new HoldButton({
        label: ACTION_LABEL[action],
        className: action,
        holdMs: HOLD_MS[action],
        shortcut: ACTION_KEY[action],
        onConfirm: () => void this.fire(action),
      });
      this.buttons.set(action, b);
      return b.el;
    };
    this.el = h(
      "section",
      { class: "emergency", "aria-label": "Commands" },
      h("div", { class: "controls" }, button("start"), h("span", {})),
      h(
        "div",
        { class: "controls", "aria-label": "Emergency controls" },
        button("hold"),
        button("resume"),
        button("return_home"),
        button("land"),
        h("div", { class: "gap" }),
        h("div", { style: "grid-column: span 2; display: grid" }, button("abort")),
      ),
      this.statusEl,
    );
    document.addEventListener("keydown", this.onKey);
  }

  destroy(): void {
    document.removeEventListener("keydown", this.onKey);
  }

  /** Enable what the current state allows; the Start row only before the start. */
  update(role: Role, agentState: string | null, online: boolean, deliveryStatus: string): void {
    for (const [action, b] of this.buttons) {
      const reason = commandBlocker(action, role, agentState, online, deliveryStatus);
      b.setEnabled(reason === null, reason);
    }
    const startRow = this.buttons.get("start")!.el.parentElement!;
    startRow.hidden = deliveryStatus !== "planned";
  }

  /** Show commands already known (from the delivery's detail). */
  load(commands: Command[]): void {
    for (const c of commands) {
      this.commands.set(c.command_id, {
        action: c.action,
        status: c.status,
        message: c.result_message,
        at: c.issued_at,
      });
    }
    this.renderStatus();
  }

  onLive(c: LiveCommand): void {
    this.commands.set(c.command_id, { action: c.action, status: c.status, message: c.message ?? "", at: c.created_at });
    this.renderStatus();
  }

  private async fire(action: CommandAction): Promise<void> {
    try {
      const c = await this.send(action);
      const known = this.commands.get(c.command_id);
      // A live result may already have arrived; never step back to pending.
      if (!known || known.status === "pending") {
        this.commands.set(c.command_id, {
          action: c.action,
          status: c.status,
          message: c.result_message,
          at: c.issued_at,
        });
      }
    } catch (err) {
      this.commands.set(`local-${Date.now()}`, {
        action,
        status: "failed",
        message: err instanceof Error ? err.message : String(err),
        at: new Date().toISOString(),
      });
    }
    this.renderStatus();
  }

  private async shortcut(e: KeyboardEvent): Promise<void> {
    if (e.ctrlKey || e.metaKey || e.altKey || e.repeat) return;
    const target = e.target as HTMLElement | null;
    if (target && (target.isContentEditable || ["INPUT", "TEXTAREA", "SELECT"].includes(target.tagName))) return;
    if (document.querySelector(".dialog-backdrop")) return;
    const action = (Object.keys(ACTION_KEY) as CommandAction[]).find((a) => ACTION_KEY[a] === e.key.toLowerCase());
    if (!action) return;
    const b = this.buttons.get(action)!;
    if (b.el.disabled || b.el.closest("[hidden]")) return;
    e.preventDefault();
    const ok = await confirmDialog({
      title: `${ACTION_LABEL[action]} — ${this.vehicleName}?`,
      message: CONSEQUENCE[action],
      confirmLabel: `Confirm ${ACTION_LABEL[action]}`,
      tone: action,
      key: ACTION_KEY[action],
    });
    if (ok) await this.fire(action);
  }

  private renderStatus(): void {
    const latest = [...this.commands.values()].sort((a, b) => b.at.localeCompare(a.at)).slice(0, 6);
    setChildren(
      this.statusEl,
      ...latest.map((c) => {
        const view = commandView(c.action, c.status, c.message);
        return h(
          "div",
          { class: `cmd-status ${view.tone}`, "data-action": c.action, "data-status": c.status },
          `${fmtClock(c.at)} ${view.text}`,
        );
      }),
    );
  }
}
