/**
 * Delivery view: the route and the vehicle live on the map, the command controls, the
 * vehicle panel, the state timeline and, during landing, the camera snapshot with the
 * detection drawn.
 */

import type L from "leaflet";
import { endpoints } from "../api/endpoints";
import type { DeliveryDetail } from "../api/types";
import type { AppContext } from "../app";
import type { CommandAction, LiveSnapshot } from "../generated/contracts";
import { ENDED_DELIVERIES } from "../lib/commands";
import { fmtDateTime, fmtDistance, fmtDuration, humanize } from "../lib/format";
import { isLandingPhase } from "../lib/stateStyle";
import type { Screen } from "../router";
import { CommandPanel } from "../ui/commandPanel";
import { confirmDialog } from "../ui/dialog";
import { h, setChildren, setText } from "../ui/dom";
import { createBaseMap } from "../ui/map";
import { RouteLayer } from "../ui/routeLayer";
import { entryOf, Timeline } from "../ui/timeline";
import { VehicleLayer } from "../ui/vehicleLayer";
import { VehiclePanel } from "../ui/vehiclePanel";

export class DeliveryScreen implements Screen {
  readonly el: HTMLElement;
  private readonly mapEl = h("div", { class: "map", role: "application", "aria-label": "Delivery map" });
  private readonly side = h("aside", { class: "side", "aria-label": "Delivery" }, h("p", {}, "Loading…"));
  private readonly statusBadge = h("span", { class: "badge", "aria-label": "Delivery status" });
  private readonly stateText = h("span", { "aria-label": "Agent state" });
  private readonly snapshotEl = h("div", { "aria-label": "Camera snapshot" });
  private readonly timeline = new Timeline();
  private map: L.Map | null = null;
  private vehicles: VehicleLayer | null = null;
  private panel: VehiclePanel | null = null;
  private commands: CommandPanel | null = null;
  private d: DeliveryDetail | null = null;
  private status = "";
  private readonly unsubscribe: (() => void)[] = [];
  private readonly snapshotBtn = h("button", { type: "button", class: "btn" }, "Camera snapshot");
  private readonly cancelBtn = h("button", { type: "button", class: "btn danger" }, "Cancel delivery");
  private readonly notice = h("div", { role: "status" });
  private snapshotTimer: ReturnType<typeof setInterval> | undefined;
  private online = false;

  constructor(
    private readonly ctx: AppContext,
    private readonly id: number,
  ) {
    this.el = h("div", { class: "split" }, this.mapEl, this.side);
  }

  mounted(): void {
    this.map = createBaseMap(this.mapEl, this.ctx.config);
    void this.load();
  }

  destroy(): void {
    clearInterval(this.snapshotTimer);
    for (const u of this.unsubscribe) u();
    this.commands?.destroy();
    this.vehicles?.destroy();
    this.map?.remove();
  }

  private async load(): Promise<void> {
    let d: DeliveryDetail;
    try {
      d = await endpoints.delivery(this.ctx.api, this.id);
    } catch (err) {
      setChildren(this.side, h("p", { class: "problem" }, err instanceof Error ? err.message : String(err)));
      return;
    }
    this.d = d;
    this.status = d.status;
    const map = this.map!;
    const route = new RouteLayer(map);
    route.show(d.points, d.vehicle.home);
    const b = route.bounds();
    if (b) map.fitBounds(b.pad(0.3), { maxZoom: 19 });
    this.vehicles = new VehicleLayer(
      map,
      this.ctx.store,
      () => d.vehicle.name,
      () => undefined,
      new Set([d.vehicle_id]),
    );
    this.vehicles.updateAll();
    this.panel = new VehiclePanel(d.vehicle_id, d.vehicle.name, this.ctx.store, () => undefined);
    this.commands = new CommandPanel(d.vehicle.name, (action) => this.send(action));
    this.commands.load(d.commands);
    for (const e of d.events) this.timeline.add(entryOf(e));

    setChildren(
      this.side,
      h("h2", {}, `Delivery #${d.id} `, this.statusBadge),
      h("p", {}, `${d.tracking_code} → ${d.parcel.recipient_name}, ${d.parcel.recipient_address}`),
      h(
        "p",
        { class: "muted" },
        `${d.vehicle_name} · ${d.points.length} points · ${fmtDistance(d.route_length_m)} each way · about ${fmtDuration(d.estimated_flight_time_s)} · created ${fmtDateTime(d.created_at)}`,
      ),
      h("p", {}, "Agent state: ", h("strong", {}, this.stateText)),
      this.ctx.canAct
        ? this.commands.el
        : h("p", { class: "muted", role: "note" }, "You are logged in as a viewer: commands are disabled."),
      this.ctx.canAct ? h("div", { class: "row" }, this.cancelBtn, this.notice) : null,
      this.ctx.canAct
        ? h(
            "div",
            { class: "row" },
            this.snapshotBtn,
            h("span", { class: "muted" }, "during landing the camera view refreshes by itself"),
          )
        : null,
      this.snapshotEl,
      this.panel.el,
      h("h3", {}, "Timeline"),
      this.timeline.el,
      h("p", {}, h("a", { href: `#/history/${d.id}` }, "Replay and plots")),
    );
    this.snapshotBtn.addEventListener("click", () => this.requestSnapshot());
    this.cancelBtn.addEventListener("click", () => void this.cancel());
    // While the vehicle looks for the marker, keep its camera view fresh (operators only:
    // a snapshot request is an action on the vehicle).
    this.snapshotTimer = setInterval(() => {
      if (this.ctx.canAct && this.online && isLandingPhase(this.agentState())) this.requestSnapshot();
    }, 3000);
    this.unsubscribe.push(
      this.ctx.store.addListener({
        vehicles: (ids) => {
          if (ids.has(d.vehicle_id)) this.refresh();
        },
        event: (e) => {
          if (e.delivery_id === d.id)
            this.timeline.add({ event_id: e.event_id, kind: e.kind, state: e.state, message: e.message, ts: e.ts });
        },
        command: (c) => {
          if (c.delivery_id === d.id) this.commands?.onLive(c);
        },
        delivery: (m) => {
          if (m.delivery_id !== d.id) return;
          this.status = m.status;
          if (m.agent_state) d.agent_state = m.agent_state;
          this.refresh();
        },
        snapshot: (s) => {
          if (s.delivery_id === d.id || s.vehicle_id === d.vehicle_id) this.showSnapshot(s);
        },
      }),
    );
    this.refresh();
  }

  private agentState(): string | null {
    const live = this.ctx.store.vehicles.get(this.d!.vehicle_id);
    const t = live?.telemetry;
    if (t && (t.delivery_id === this.d!.id || t.delivery_id == null) && !ENDED_DELIVERIES.has(this.status))
      return t.state;
    return live?.presence?.delivery_id === this.d!.id
      ? (live.presence.agent_state ?? this.d!.agent_state)
      : this.d!.agent_state;
  }

  private refresh(): void {
    const d = this.d!;
    const state = this.agentState();
    setText(this.statusBadge, humanize(this.status));
    this.statusBadge.className = `badge ${this.status}`;
    setText(this.stateText, humanize(state));
    const live = this.ctx.store.vehicles.get(d.vehicle_id);
    const online = !!live?.presence && live.presence.status !== "offline" && live.presence.link.connected;
    this.online = online;
    this.snapshotBtn.disabled = !online;
    this.cancelBtn.hidden = this.status !== "planned";
    this.commands?.update(this.ctx.user.role, state, online, this.status);
    this.vehicles?.update([d.vehicle_id]);
    if (live) this.panel?.update(live, { destination: d.points.at(-1) ?? null, home: d.vehicle.home });
    if (
      !isLandingPhase(state) &&
      state !== "landed" &&
      this.snapshotEl.childElementCount &&
      ENDED_DELIVERIES.has(this.status)
    ) {
      setChildren(this.snapshotEl);
    }
  }

  private async cancel(): Promise<void> {
    const ok = await confirmDialog({
      title: `Cancel delivery #${this.id}?`,
      message: "It will not fly; its parcel can be planned again.",
      confirmLabel: "Cancel delivery",
      tone: "abort",
    });
    if (!ok) return;
    try {
      this.status = (await endpoints.cancelDelivery(this.ctx.api, this.id)).status;
      this.refresh();
    } catch (err) {
      setChildren(this.notice, h("span", { class: "problem" }, err instanceof Error ? err.message : String(err)));
    }
  }

  private requestSnapshot(): void {
    endpoints.requestSnapshot(this.ctx.api, this.d!.vehicle_id).catch(() => undefined);
  }

  private send(action: CommandAction) {
    if (action === "start") {
      return endpoints.startDelivery(this.ctx.api, this.id).then((out) => {
        this.status = out.delivery.status;
        this.refresh();
        return out.command;
      });
    }
    return endpoints.command(this.ctx.api, this.id, action);
  }

  private showSnapshot(s: LiveSnapshot): void {
    const box = s.detection_box_px;
    const pct = (v: number, of: number) => `${((100 * v) / of).toFixed(2)}%`;
    setChildren(
      this.snapshotEl,
      h("h3", {}, `Camera · ${humanize(s.reason)} · ${fmtDateTime(s.taken_at)}`),
      h(
        "div",
        { class: "snapshot" },
        h("img", {
          src: s.url,
          alt: `Camera snapshot${box ? " with the detected marker outlined" : ", no marker detected"}`,
          width: s.width,
          height: s.height,
        }),
        box
          ? h("div", {
              class: "box",
              "aria-label": `Detected marker, score ${(s.detection_score ?? 0).toFixed(2)}`,
              style: `left:${pct(box[0], s.width)};top:${pct(box[1], s.height)};width:${pct(box[2] - box[0], s.width)};height:${pct(box[3] - box[1], s.height)}`,
            })
          : null,
      ),
    );
  }
}
