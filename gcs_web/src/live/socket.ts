/**
 * The browser end of the GCS live stream (skydrop_contracts/live.py): one WebSocket,
 * authenticated by the session cookie, frames that are JSON arrays of messages. The UI
 * takes every vehicle (alarms are fleet-wide), so it never sends a subscription.
 * Reconnects with capped backoff; the GCS then sends a fresh `state` message.
 */

import type { LiveFrame } from "../generated/contracts";

export const LIVE_PATH = "/api/live";
const CLOSE_UNAUTHORIZED = 4401;

export type LinkState = "connecting" | "open" | "closed";

export interface LiveSocketHandlers {
  /** Called with every frame; `receivedAt` is performance.now() at arrival. */
  onFrame(frame: LiveFrame, receivedAt: number): void;
  onState(state: LinkState): void;
  onUnauthorized(): void;
}

export class LiveSocket {
  private ws: WebSocket | null = null;
  private retryMs = 500;
  private timer: ReturnType<typeof setTimeout> | null = null;
  private stopped = false;

  constructor(
    private readonly url: string,
    private readonly handlers: LiveSocketHandlers,
  ) {}

  static urlFor(location: Location): string {
    const scheme = location.protocol === "https:" ? "wss:" : "ws:";
    return `${scheme}//${location.host}${LIVE_PATH}`;
  }

  start(): void {
    this.stopped = false;
    this.open();
  }

  stop(): void {
    this.stopped = true;
    if (this.timer) clearTimeout(this.timer);
    this.ws?.close(1000);
    this.ws = null;
  }

  private open(): void {
    this.handlers.onState("connecting");
    const ws = new WebSocket(this.url);
    this.ws = ws;
    ws.onopen = () => {
      this.retryMs = 500;
      this.handlers.onState("open");
    };
    ws.onmessage = (ev: MessageEvent) => {
      const receivedAt = performance.now();
      if (typeof ev.data !== "string") return;
      let frame: unknown;
      try {
        frame = JSON.parse(ev.data);
      } catch {
        return; // a broken frame must not take the screen down; the next one will come
      }
      if (Array.isArray(frame)) this.handlers.onFrame(frame as LiveFrame, receivedAt);
    };
    ws.onclose = (ev: CloseEvent) => {
      if (this.ws !== ws) return;
      this.ws = null;
      this.handlers.onState("closed");
      if (ev.code === CLOSE_UNAUTHORIZED) {
        this.handlers.onUnauthorized();
        return;
      }
      if (this.stopped) return;
      this.timer = setTimeout(() => this.open(), this.retryMs);
      this.retryMs = Math.min(this.retryMs * 2, 8000);
    };
  }
}
