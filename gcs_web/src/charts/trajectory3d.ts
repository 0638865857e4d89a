/**
 * The 3-D trajectory view (the paper's Figure 9): the flown track in East-North-Up
 * metres about the start, with the planned route, a ground grid and axes; drag to
 * turn it, the wheel to zoom. Plain canvas, no 3-D library.
 */

import { type Enu, extent, projectEnu, type View } from "../lib/trajectory";

export interface TrajectoryData {
  track: Enu[];
  route: Enu[];
  /** Estimated marker positions during the landing. */
  estimates: Enu[];
}

export class Trajectory3d {
  readonly canvas: HTMLCanvasElement;
  private view: View = { yaw: -0.6, pitch: 0.5 };
  private zoom = 1;
  private data: TrajectoryData = { track: [], route: [], estimates: [] };
  private cursor: number | null = null;

  constructor(width = 520, height = 380) {
    this.canvas = document.createElement("canvas");
    this.canvas.width = width;
    this.canvas.height = height;
    this.canvas.setAttribute("role", "img");
    this.canvas.setAttribute("aria-label", "3-D trajectory: drag to rotate, wheel to zoom");
    let drag: { x: number; y: number; view: View } | null = null;
    this.canvas.addEventListener("pointerdown", (e) => {
      drag = { x: e.clientX, y: e.clientY, view: { ...this.view } };
      this.canvas.setPointerCapture(e.pointerId);
    });
    this.canvas.addEventListener("pointermove", (e) => {
      if (!drag) return;
      this.view = {
        yaw: drag.view.yaw + (e.clientX - drag.x) * 0.01,
        pitch: Math.max(0, Math.min(Math.PI / 2, drag.view.pitch + (e.clientY - drag.y) * 0.01)),
      };
      this.draw();
    });
    this.canvas.addEventListener("pointerup", () => (drag = null));
    this.canvas.addEventListener("wheel", (e) => {
      e.preventDefault();
      this.zoom = Math.max(0.3, Math.min(8, this.zoom * (e.deltaY < 0 ? 1.15 : 1 / 1.15)));
      this.draw();
    });
  }

  set(data: TrajectoryData): void {
    this.data = data;
    this.draw();
  }

  /** Highlight the track sample at `index` (the replay position). */
  setCursor(index: number | null): void {
    this.cursor = index;
    this.draw();
  }

  draw(): void {
    const ctx = this.canvas.getContext("2d");
    if (!ctx) return;
    const { width: W, height: H } = this.canvas;
    ctx.clearRect(0, 0, W, H);
    ctx.fillStyle = "#fbfcfd";
    ctx.fillRect(0, 0, W, H);
    const all = [...this.data.track, ...this.data.route, { e: 0, n: 0, u: 0 }];
    const ext = extent(all);
    if (!ext) return;
    const centre = { e: (ext.min.e + ext.max.e) / 2, n: (ext.min.n + ext.max.n) / 2, u: 0 };
    const span = Math.max(ext.max.e - ext.min.e, ext.max.n - ext.min.n, (ext.max.u - ext.min.u) * 2, 10);
    const scale = (Math.min(W, H) / span) * 0.8 * this.zoom;
    const toScreen = (p: Enu) => {
      const q = projectEnu({ e: p.e - centre.e, n: p.n - centre.n, u: p.u }, this.view);
      return [W / 2 + q.x * scale, H * 0.6 - q.y * scale] as const;
    };
    const line = (pts: Enu[], color: string, width: number, dash: number[] = []) => {
      if (pts.length < 2) return;
      ctx.strokeStyle = color;
      ctx.lineWidth = width;
      ctx.setLineDash(dash);
      ctx.beginPath();
      pts.forEach((p, i) => {
        const [x, y] = toScreen(p);
        if (i === 0) ctx.moveTo(x, y);
        else ctx.lineTo(x, y);
      });
      ctx.stroke();
      ctx.setLineDash([]);
    };
    // Ground grid at the start's height, 1-2-5 spacing.
    const step = 10 ** Math.floor(Math.log10(span / 4));
    const g0 = { e: Math.floor(ext.min.e / step) * step, n: Math.floor(ext.min.n / step) * step };
    const g1 = { e: Math.ceil(ext.max.e / step) * step, n: Math.ceil(ext.max.n / step) * step };
    for (let e = g0.e; e <= g1.e + 1e-9; e += step)
      line(
        [
          { e, n: g0.n, u: 0 },
          { e, n: g1.n, u: 0 },
        ],
        "#e1e6ec",
        1,
      );
    for (let n = g0.n; n <= g1.n + 1e-9; n += step)
      line(
        [
          { e: g0.e, n, u: 0 },
          { e: g1.e, n, u: 0 },
        ],
        "#e1e6ec",
        1,
      );
    // Axes from the start: E red, N green, Up blue, 20 % of the span.
    const a = span * 0.2;
    const axes: [Enu, string, string][] = [
      [{ e: a, n: 0, u: 0 }, "#c0262d", "E"],
      [{ e: 0, n: a, u: 0 }, "#17803d", "N"],
      [{ e: 0, n: 0, u: a }, "#1f5fbf", "Up"],
    ];
    ctx.font = "12px sans-serif";
    for (const [tip, color, name] of axes) {
      line([{ e: 0, n: 0, u: 0 }, tip], color, 1.5);
      const [x, y] = toScreen(tip);
      ctx.fillStyle = color;
      ctx.fillText(`${name} ${a.toFixed(0)} m`, x + 3, y - 3);
    }
    // Drop lines from the track to the ground every few samples: they carry the depth cue.
    const track = this.data.track;
    const every = Math.max(1, Math.floor(track.length / 40));
    for (let i = 0; i < track.length; i += every) line([track[i], { ...track[i], u: 0 }], "rgba(31,95,191,0.15)", 1);
    line(
      track.map((p) => ({ ...p, u: 0 })),
      "rgba(90,100,110,0.35)",
      1.5,
    );
    line(this.data.route, "#7a3fb8", 1.5, [5, 4]);
    line(track, "#1f5fbf", 2.5);
    ctx.fillStyle = "#c0262d";
    for (const p of this.data.estimates) {
      const [x, y] = toScreen(p);
      ctx.fillRect(x - 1.5, y - 1.5, 3, 3);
    }
    this.data.route.forEach((p, i) => {
      const [x, y] = toScreen(p);
      ctx.fillStyle = "#7a3fb8";
      ctx.beginPath();
      ctx.arc(x, y, 4, 0, Math.PI * 2);
      ctx.fill();
      ctx.fillText(String(i + 1), x + 5, y - 5);
    });
    if (this.cursor !== null && track[this.cursor]) {
      const [x, y] = toScreen(track[this.cursor]);
      ctx.strokeStyle = "#d79500";
      ctx.lineWidth = 3;
      ctx.beginPath();
      ctx.arc(x, y, 7, 0, Math.PI * 2);
      ctx.stroke();
    }
    ctx.fillStyle = "#5d6b7a";
    ctx.fillText("track (blue), ground track (grey), planned route (purple), marker estimates (red)", 8, H - 8);
  }
}
