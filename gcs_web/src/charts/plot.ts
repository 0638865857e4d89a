/**
 * Small uPlot wrappers: one look for every 2-D figure (altitude profile, landing
 * error against height, estimate scatter). Series are lines or points; x need not be
 * time.
 */

import uPlot from "uplot";
import "uplot/dist/uPlot.min.css";

export interface SeriesSpec {
  label: string;
  color: string;
  /** Points only (a scatter), no line. */
  points?: boolean;
  dash?: number[];
}

export interface PlotSpec {
  title: string;
  xLabel: string;
  yLabel: string;
  /** x in seconds is shown as time since start when true. */
  xIsTime?: boolean;
  width?: number;
  height?: number;
  series: SeriesSpec[];
  /** Same scale on both axes (maps of offsets). */
  equalAxes?: boolean;
}

export function createPlot(el: HTMLElement, spec: PlotSpec, data: (number | null)[][]): uPlot {
  const width = spec.width ?? Math.max(360, el.clientWidth || 420);
  const opts: uPlot.Options = {
    title: spec.title,
    width,
    height: spec.height ?? 260,
    scales: { x: { time: false } },
    axes: [
      {
        label: spec.xLabel,
        values: spec.xIsTime
          ? (_u, splits) => splits.map((s) => `${Math.floor(s / 60)}:${String(Math.round(s % 60)).padStart(2, "0")}`)
          : undefined,
      },
      { label: spec.yLabel },
    ],
    series: [
      { label: spec.xLabel },
      ...spec.series.map((s) => ({
        label: s.label,
        stroke: s.color,
        width: s.points ? 0 : 2,
        dash: s.dash,
        spanGaps: false,
        paths: s.points ? () => null : undefined,
        points: s.points ? { show: true, size: 5, fill: s.color, stroke: s.color } : { show: false },
      })),
    ],
  };
  if (spec.equalAxes) {
    const flat = (i: number) => data[i].filter((v): v is number => v !== null);
    const all = [...flat(0), ...data.slice(1).flatMap((_, i) => flat(i + 1))];
    const lim = Math.max(0.1, ...all.map(Math.abs)) * 1.1;
    opts.scales = { x: { time: false, range: [-lim, lim] }, y: { range: [-lim, lim] } };
  }
  const plot = new uPlot(opts, data as uPlot.AlignedData, el);
  plot.root.setAttribute("role", "img");
  plot.root.setAttribute("aria-label", spec.title);
  return plot;
}
