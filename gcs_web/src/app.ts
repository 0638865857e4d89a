/**
 * The logged-in application: top bar, persistent alarm bar, the live connection and
 * the hash router that swaps screens. Everything a screen needs comes in its context.
 */

import type { Api } from "./api/client";
import { endpoints } from "./api/endpoints";
import type { UiConfig, User, Vehicle } from "./api/types";
import { fmtClock } from "./lib/format";
import { LiveSocket } from "./live/socket";
import { LiveStore } from "./live/store";
import { matchRoute, NAV, type Screen } from "./router";
import { h, setChildren, setText } from "./ui/dom";

export interface AppContext {
  api: Api;
  config: UiConfig;
  user: User;
  /** Operators and admins act; viewers only see. */
  canAct: boolean;
  store: LiveStore;
  vehicles: VehicleDirectory;
  navigate(hash: string): void;
}

/** The vehicle list, fetched once and refreshed when an unknown vehicle shows up live. */
export class VehicleDirectory {
  private byId = new Map<number, Vehicle>();
  private loading: Promise<void> | null = null;
  private readonly listeners = new Set<() => void>();

  constructor(private readonly api: Api) {}

  all(): Vehicle[] {
    return [...this.byId.values()].sort((a, b) => a.name.localeCompare(b.name));
  }

  get(id: number): Vehicle | undefined {
    return this.byId.get(id);
  }

  name(id: number): string {
    return this.byId.get(id)?.name ?? `vehicle ${id}`;
  }

  refresh(): Promise<void> {
    this.loading ??= endpoints
      .vehicles(this.api)
      .then((page) => {
        this.byId = new Map(page.items.map((v) => [v.id, v]));
        for (const l of this.listeners) l();
      })
      .finally(() => {
        this.loading = null;
      });
    return this.loading;
  }

  onChange(listener: () => void): () => void {
    this.listeners.add(listener);
    return () => this.listeners.delete(listener);
  }
}

export class App {
  private readonly root: HTMLElement;
  private readonly main = h("main", { id: "main" });
  private readonly alarmBar = h("section", { class: "alarms", "aria-label": "Alarms", role: "alert" });
  private readonly streamBadge = h(
    "span",
    { class: "stream", role: "status", "aria-label": "Live stream" },
    "connecting",
  );
  private readonly nav = h("nav", { "aria-label": "Screens" });
  private readonly ctx: AppContext;
  private readonly socket: LiveSocket;
  private screen: Screen | null = null;
  private readonly timers: ReturnType<typeof setInterval>[] = [];
  private readonly onHash = () => this.route();

  constructor(
    root: HTMLElement,
    api: Api,
    config: UiConfig,
    user: User,
    private readonly onLogout: () => void,
  ) {
    this.root = root;
    const store = new LiveStore({
      staleMs: config.telemetry_stale_s * 1000,
      trailLength: 600,
    });
    this.ctx = {
      api,
      config,
      user,
      canAct: user.role !== "viewer",
      store,
      vehicles: new VehicleDirectory(api),
      navigate: (hash) => {
        if (location.hash === hash) this.route();
        else location.hash = hash;
      },
    };
    this.socket = new LiveSocket(LiveSocket.urlFor(location), {
      onFrame: (frame, at) => store.ingest(frame, at),
      onState: (s) => {
        store.setLinkState(s);
        setText(this.streamBadge, s === "open" ? "live" : s);
        this.streamBadge.className = `stream ${s}`;
      },
      onUnauthorized: () => this.onLogout(),
    });
  }

  start(): void {
    const logout = h(
      "button",
      {
        type: "button",
        onclick: async () => {
          await endpoints.logout(this.ctx.api).catch(() => undefined);
          this.onLogout();
        },
      },
      "Log out",
    );
    setChildren(
      this.root,
      h(
        "div",
        { class: "app" },
        h(
          "header",
          { class: "topbar" },
          h("span", { class: "brand" }, "SKYDROP"),
          this.nav,
          h("span", { class: "spacer" }),
          this.streamBadge,
          h("span", { class: "who" }, `${this.ctx.user.username} · ${this.ctx.user.role}`),
          logout,
        ),
        this.alarmBar,
        this.main,
      ),
    );
    this.ctx.store.addListener({ alarms: () => this.renderAlarms() });
    // A vehicle registered after the page loaded shows up live first: fetch the list
    // again, once per unknown id.
    const asked = new Set<number>();
    this.ctx.store.addListener({
      vehicles: (ids) => {
        for (const id of ids) {
          if (this.ctx.vehicles.get(id) || asked.has(id)) continue;
          asked.add(id);
          void this.ctx.vehicles.refresh().catch(() => undefined);
        }
      },
    });
    void this.ctx.vehicles.refresh().catch(() => undefined);
    this.socket.start();
    this.timers.push(setInterval(() => this.ctx.store.checkStale(), 1000));
    // Read-only figures for diagnostics and benchmarks/ui_bench (no control surface).
    (window as unknown as { skydropDiagnostics?: () => object }).skydropDiagnostics = () => ({
      renderLatencyMs: this.ctx.store.renderLatency.values(),
      frameWorkMs: this.ctx.store.frameWork.values(),
      telemetryShown: this.ctx.store.renderLatency.count,
      framesDrawn: this.ctx.store.frameWork.count,
      droppedTelemetry: this.ctx.store.droppedTelemetry,
      vehicles: this.ctx.store.vehicles.size,
    });
    window.addEventListener("hashchange", this.onHash);
    this.route();
  }

  stop(): void {
    window.removeEventListener("hashchange", this.onHash);
    this.timers.forEach(clearInterval);
    this.socket.stop();
    this.screen?.destroy();
    this.screen = null;
  }

  private route(): void {
    const hash = location.hash || "#/live";
    const found = matchRoute(hash);
    if (!found) {
      location.hash = "#/live";
      return;
    }
    this.screen?.destroy();
    setChildren(
      this.nav,
      ...NAV.filter((n) => this.ctx.canAct || !n.actOnly).map((n) =>
        h("a", { href: n.hash, "aria-current": found.nav === n.hash ? "page" : null }, n.label),
      ),
    );
    this.screen = found.create(this.ctx, found.params);
    setChildren(this.main, this.screen.el);
    this.screen.mounted?.();
  }

  private renderAlarms(): void {
    const alarms = this.ctx.store.alarms.list();
    setChildren(
      this.alarmBar,
      ...alarms.map((a) => {
        const who = a.vehicleId === null ? "Ground station" : this.ctx.vehicles.name(a.vehicleId);
        return h(
          "div",
          { class: `alarm${a.restoredAt ? " restored" : ""}`, "data-alarm": a.key },
          h("span", {}, `⚠ ${who}: ${a.message}`),
          h(
            "span",
            { class: "when" },
            `since ${fmtClock(a.raisedAt.toISOString())}`,
            a.event ? "" : a.restoredAt ? ` · restored ${fmtClock(a.restoredAt.toISOString())}` : " · still lost",
          ),
          h(
            "button",
            {
              type: "button",
              onclick: () => this.ctx.store.acknowledge(a.key),
              "aria-label": `Acknowledge ${who}: ${a.message}`,
            },
            "Acknowledge",
          ),
        );
      }),
    );
  }
}
