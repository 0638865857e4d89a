/**
 * One delivery after the fact: replay of the flown track on the map with a time
 * slider, altitude profile, 3-D trajectory (Figure 9), landing figures and the
 * estimate-error-against-height plot (Figure 7), the timeline, and exports.
 */

import L from "leaflet";
import type uPlot from "uplot";
import { endpoints } from "../api/endpoints";
import type { DeliveryDetail, TrackPoint } from "../api/types";
import type { AppContext } from "../app";
import { createPlot } from "../charts/plot";
import { Trajectory3d } from "../charts/trajectory3d";
import {
  fmtAltitude,
  fmtClock,
  fmtDateTime,
  fmtDistance,
  fmtDuration,
  fmtNumber,
  fmtPercent,
  humanize,
} from "../lib/format";
import { analyseLanding, parseLandingEstimate, REFERENCE_MAX_HEIGHT_M } from "../lib/landing";
import { interpolateTrack, toEnu } from "../lib/trajectory";
import type { Screen } from "../router";
import { h, setChildren, setText } from "../ui/dom";
import { createBaseMap } from "../ui/map";
import { RouteLayer } from "../ui/routeLayer";
import { entryOf, Timeline } from "../ui/timeline";

const SPEEDS = [1, 5, 20, 60];

export class HistoryDetailScreen implements Screen {
  readonly el: HTMLElement;
  private readonly mapEl = h("div", {
    class: "map",
    style: "height: 420px",
    role: "application",
    "aria-label": "Replay map",
  });
  private readonly body = h("div", {}, h("p", {}, "Loading…"));
  private readonly slider = h("input", { type: "range", min: 0, max: 1000, value: 0, "aria-label": "Replay time" });
  private readonly clock = h("span", { class: "muted", role: "status", "aria-label": "Replay position" });
  private readonly playBtn = h("button", { type: "button", class: "btn" }, "▶ Play");
  private readonly speed = h(
    "select",
    { "aria-label": "Replay speed" },
    ...SPEEDS.map((s) => h("option", { value: s }, `×${s}`)),
  );
  private map: L.Map | null = null;
  private marker: L.Marker | null = null;
  private flown: L.Polyline | null = null;
  private track: TrackPoint[] = [];
  private t0 = 0;
  private t1 = 0;
  private playing = 0;
  private plots: uPlot[] = [];
  private trajectory: Trajectory3d | null = null;

  constructor(
    private readonly ctx: AppContext,
    private readonly id: number,
  ) {
    this.slider.addEventListener("input", () => this.seek(Number(this.slider.value) / 1000));
    this.playBtn.addEventListener("click", () => this.togglePlay());
    this.speed.value = "20";
    this.el = h(
      "div",
      { class: "page", style: "max-width: none" },
      h("h2", {}, `Delivery #${id} — replay`),
      this.mapEl,
      h("div", { class: "replay" }, this.playBtn, this.speed, this.slider, this.clock),
      this.body,
    );
  }

  mounted(): void {
    this.map = createBaseMap(this.mapEl, this.ctx.config);
    void this.load();
  }

  destroy(): void {
    cancelAnimationFrame(this.playing);
    for (const p of this.plots) p.destroy();
    this.map?.remove();
  }

  private async load(): Promise<void> {
    let d: DeliveryDetail;
    try {
      d = await endpoints.delivery(this.ctx.api, this.id);
    } catch (err) {
      setChildren(this.body, h("p", { class: "problem" }, err instanceof Error ? err.message : String(err)));
      return;
    }
    this.track = d.track;
    this.drawMap(d);
    const timeline = new Timeline();
    for (const e of d.events) timeline.add(entryOf(e));
    const plots = h("div", { class: "plots" });
    const files = endpoints.exports(d.id);
    setChildren(
      this.body,
      h(
        "div",
        { class: "card" },
        h(
          "p",
          {},
          h("span", { class: `badge ${d.status}` }, humanize(d.status)),
          ` ${d.tracking_code} · ${d.vehicle_name} · ${d.parcel.recipient_address}`,
        ),
        h(
          "p",
          { class: "muted" },
          `created ${fmtDateTime(d.created_at)} · started ${fmtDateTime(d.started_at)} · ended ${fmtDateTime(d.ended_at)} · ${fmtDistance(d.route_length_m)} each way · ${d.track.length} track samples`,
        ),
        d.result ? h("p", {}, d.result) : null,
        h(
          "div",
          { class: "row", role: "group", "aria-label": "Exports" },
          h("strong", {}, "Export:"),
          h("a", { class: "btn", href: files.trackCsv, download: "" }, "Track CSV"),
          h("a", { class: "btn", href: files.trackGeojson, download: "" }, "Track GeoJSON"),
          h("a", { class: "btn", href: files.routePlan, download: "" }, "Route QGC .plan"),
          h("a", { class: "btn", href: files.routeGeojson, download: "" }, "Route GeoJSON"),
        ),
      ),
      plots,
      this.confirmation(files.snapshot),
      h("div", { class: "card" }, h("h3", {}, "Timeline"), timeline.el),
    );
    this.drawPlots(d, plots);
    this.seek(1);
  }

  /** The delivery's confirmation snapshot (after the drop), if the agent sent one. */
  private confirmation(url: string): HTMLElement {
    const card = h("figure", { class: "card", "aria-label": "Delivery snapshot", hidden: true });
    const img = h("img", {
      src: url,
      alt: "Camera snapshot of the delivery",
      style: "max-width: 480px; display: block",
    });
    img.addEventListener("load", () => (card.hidden = false));
    card.append(h("figcaption", {}, h("strong", {}, "Camera at the drop")), img);
    return card;
  }

  private drawMap(d: DeliveryDetail): void {
    const map = this.map!;
    const route = new RouteLayer(map);
    route.show(d.points, d.vehicle.home);
    const latlngs = d.track.map((p) => [p.lat, p.lon] as [number, number]);
    L.polyline(latlngs, { color: "#8895a5", weight: 2, opacity: 0.7 }).addTo(map);
    this.flown = L.polyline([], { color: "#1f5fbf", weight: 3 }).addTo(map);
    this.marker = L.marker(latlngs[0] ?? [d.points[0].lat, d.points[0].lon], {
      icon: L.divIcon({
        className: "veh-icon s-flying",
        html: '<svg viewBox="-15 -15 30 30"><path d="M0,-13 L9,11 L0,6 L-9,11 Z"/></svg>',
        iconSize: [30, 30],
        iconAnchor: [15, 15],
      }),
      title: "Replay position",
      alt: "Replay position",
    }).addTo(map);
    const b = L.latLngBounds([...latlngs, ...d.points.map((p) => [p.lat, p.lon] as [number, number])]);
    if (b.isValid()) map.fitBounds(b.pad(0.2), { maxZoom: 19 });
    this.t0 = d.track.length ? Date.parse(d.track[0].ts) : 0;
    this.t1 = d.track.length ? Date.parse(d.track[d.track.length - 1].ts) : 0;
    this.slider.disabled = d.track.length < 2;
    this.playBtn.disabled = d.track.length < 2;
  }

  private seek(f: number): void {
    if (!this.track.length) {
      setText(this.clock, "no track recorded");
      return;
    }
    const t = this.t0 + (this.t1 - this.t0) * Math.max(0, Math.min(1, f));
    const pos = interpolateTrack(this.track, t);
    if (!pos) return;
    this.slider.value = String(Math.round(f * 1000));
    this.marker?.setLatLng([pos.lat, pos.lon]);
    const sample = this.track[pos.index];
    const heading = sample.heading_rad;
    const svg = this.marker?.getElement()?.querySelector("svg");
    if (svg && heading != null) svg.style.transform = `rotate(${(heading * 180) / Math.PI}deg)`;
    this.flown?.setLatLngs([
      ...this.track.slice(0, pos.index + 1).map((p) => [p.lat, p.lon] as [number, number]),
      [pos.lat, pos.lon],
    ]);
    setText(
      this.clock,
      `${fmtDuration((t - this.t0) / 1000)} / ${fmtDuration((this.t1 - this.t0) / 1000)} · ${fmtClock(new Date(t).toISOString())} · ${fmtAltitude(pos.alt_amsl)} AMSL · ${humanize(sample.agent_state)} · ${fmtPercent(sample.battery_pct)}`,
    );
    this.trajectory?.setCursor(pos.index);
  }

  private togglePlay(): void {
    if (this.playing) {
      cancelAnimationFrame(this.playing);
      this.playing = 0;
      setText(this.playBtn, "▶ Play");
      return;
    }
    setText(this.playBtn, "❚❚ Pause");
    let f = Number(this.slider.value) / 1000;
    if (f >= 1) f = 0;
    let last = performance.now();
    const duration = Math.max(1, this.t1 - this.t0);
    const step = (now: number) => {
      f += ((now - last) * Number(this.speed.value)) / duration;
      last = now;
      this.seek(f);
      if (f >= 1) {
        this.playing = 0;
        setText(this.playBtn, "▶ Play");
        return;
      }
      this.playing = requestAnimationFrame(step);
    };
    this.playing = requestAnimationFrame(step);
  }

  private drawPlots(d: DeliveryDetail, container: HTMLElement): void {
    const box = (title: string, note?: string) => {
      const el = h("figure", { class: "plot", "aria-label": title });
      container.append(el);
      return { el, note: note ? h("figcaption", { class: "muted" }, note) : null };
    };
    const secs = d.track.map((p) => (Date.parse(p.ts) - this.t0) / 1000);

    const alt = box("Altitude profile");
    if (d.track.length >= 2) {
      this.plots.push(
        createPlot(
          alt.el,
          {
            title: "Altitude profile",
            xLabel: "time since start (m:ss)",
            yLabel: "altitude (m)",
            xIsTime: true,
            series: [
              { label: "AMSL", color: "#1f5fbf" },
              { label: "above home", color: "#17803d", dash: [6, 4] },
            ],
          },
          [secs, d.track.map((p) => p.alt_amsl), d.track.map((p) => p.alt_rel)],
        ),
      );
    } else alt.el.append(h("p", { class: "muted" }, "Altitude profile: no track recorded."));

    const traj = box("3-D trajectory");
    const origin = d.points[0];
    const estimates = d.events
      .filter((e) => e.kind === "landing_estimate")
      .map((e) => parseLandingEstimate(e.ts, e.body))
      .filter((e): e is NonNullable<typeof e> => e !== null);
    this.trajectory = new Trajectory3d(Math.max(360, traj.el.clientWidth - 20 || 500), 360);
    traj.el.append(
      h("figcaption", {}, h("strong", {}, "3-D trajectory"), " (East-North-Up about the start; drag to rotate)"),
      this.trajectory.canvas,
    );
    this.trajectory.set({
      track: toEnu(origin, d.track),
      route: toEnu(origin, d.points),
      estimates: toEnu(
        origin,
        estimates.map((e) => ({ lat: e.lat, lon: e.lon, alt_amsl: d.points[d.points.length - 1].alt_amsl })),
      ),
    });

    const destination = d.points[d.points.length - 1];
    const analysis = analyseLanding(estimates, destination);
    const truthLabel = estimates.some((e) => e.truth) ? "vs true marker" : "vs planned destination dp_n";
    const err = box("Landing estimate error against height");
    if (analysis.points.length) {
      const hasTruth = analysis.rmseTruthM !== null;
      this.plots.push(
        createPlot(
          err.el,
          {
            title: "Marker estimate error against height (Figure 7)",
            xLabel: "height above marker (m)",
            yLabel: "horizontal error (m)",
            series: [
              { label: "vs mean of 0–0.5 m estimates", color: "#c0262d", points: true },
              ...(hasTruth ? [{ label: truthLabel, color: "#1f5fbf", points: true }] : []),
            ],
          },
          [
            analysis.points.map((p) => p.heightM),
            analysis.points.map((p) => p.errorM),
            ...(hasTruth ? [analysis.points.map((p) => p.truthErrorM)] : []),
          ],
        ),
      );
      err.el.append(
        h(
          "p",
          { "aria-label": "Landing RMSE" },
          `RMSE ${fmtNumber(analysis.rmseM, 3, "m")} against the mean of the ${analysis.referenceCount} estimates below ${REFERENCE_MAX_HEIGHT_M} m`,
          hasTruth ? ` · ${fmtNumber(analysis.rmseTruthM, 3, "m")} ${truthLabel.replace("vs", "against")}` : "",
          ` · ${analysis.points.length} estimates`,
        ),
      );
      const sorted = [...analysis.points].sort((a, b) => a.eastM - b.eastM);
      const scatter = box("Landing estimates around the marker");
      this.plots.push(
        createPlot(
          scatter.el,
          {
            title: "Estimated marker position, offset from the reference",
            xLabel: "east (m)",
            yLabel: "north (m)",
            equalAxes: true,
            series: [{ label: "estimate", color: "#7a3fb8", points: true }],
          },
          [sorted.map((p) => p.eastM), sorted.map((p) => p.northM)],
        ),
      );
    } else {
      err.el.append(
        h("h4", {}, "Landing estimate error against height"),
        h(
          "p",
          { class: "muted" },
          estimates.length
            ? `No estimates below ${REFERENCE_MAX_HEIGHT_M} m to serve as the reference.`
            : "No landing estimates recorded (no vision landing in this delivery).",
        ),
      );
    }

    const fig = box("Landing figures");
    const lr = d.landing_result ?? {};
    const landings = d.events.filter((e) => e.kind === "landed");
    const value = (v: unknown) =>
      typeof v === "number" ? fmtNumber(v, 3) : v && typeof v === "object" ? JSON.stringify(v) : String(v ?? "—");
    fig.el.append(
      h("h4", {}, "Landing figures"),
      Object.keys(lr).length
        ? h(
            "dl",
            { class: "summary" },
            ...Object.entries(lr).flatMap(([k, v]) => [h("dt", {}, humanize(k)), h("dd", {}, value(v))]),
          )
        : h("p", { class: "muted" }, "No vision landing result reported."),
      h("p", {}, `Landing error at the destination: ${fmtNumber(d.landing_error_m, 3, "m")}`),
      ...(landings.length
        ? [
            h(
              "table",
              { class: "list", "aria-label": "Landings" },
              h(
                "thead",
                {},
                h("tr", {}, ...["Time", "Phase", "Off target", "Range finder"].map((c) => h("th", {}, c))),
              ),
              h(
                "tbody",
                {},
                ...landings.map((e) =>
                  h(
                    "tr",
                    {},
                    h("td", {}, fmtClock(e.ts)),
                    h("td", {}, humanize(e.agent_state)),
                    h("td", {}, fmtNumber(e.body.target_error_m as number | null, 2, "m")),
                    h("td", {}, fmtNumber(e.body.range_m as number | null, 2, "m")),
                  ),
                ),
              ),
            ),
          ]
        : []),
    );
  }
}
