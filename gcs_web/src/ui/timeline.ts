/** The delivery's state timeline: every agent event in order, newest at the bottom. */

import type { DeliveryEvent } from "../api/types";
import { fmtClock, humanize } from "../lib/format";
import { h } from "./dom";

export interface TimelineEntry {
  event_id: string;
  kind: string;
  state: string;
  message: string;
  ts: string;
}

export function entryOf(e: DeliveryEvent): TimelineEntry {
  return { event_id: e.event_id, kind: e.kind, state: e.agent_state, message: e.message, ts: e.ts };
}

export class Timeline {
  readonly el = h("ol", { class: "timeline", "aria-label": "Delivery timeline" });
  private readonly seen = new Set<string>();
  private entries: TimelineEntry[] = [];

  add(e: TimelineEntry): void {
    if (this.seen.has(e.event_id)) return;
    this.seen.add(e.event_id);
    this.entries.push(e);
    const ordered = this.entries.length > 1 && this.entries[this.entries.length - 2].ts > e.ts;
    if (ordered) {
      this.entries.sort((a, b) => a.ts.localeCompare(b.ts));
      this.el.replaceChildren(...this.entries.map((x) => this.item(x)));
    } else this.el.append(this.item(e));
    this.el.scrollTop = this.el.scrollHeight;
  }

  private item(e: TimelineEntry): HTMLElement {
    const text = e.kind === "state_changed" ? `→ ${humanize(e.state)}` : humanize(e.kind);
    return h(
      "li",
      { class: `k-${e.kind}`, "data-kind": e.kind, "data-state": e.state },
      h("time", { datetime: e.ts }, fmtClock(e.ts)),
      h("strong", {}, text),
      e.message ? ` ${e.message}` : null,
    );
  }
}
