/**
 * The delivery points of the route editor as a table: role, latitude, longitude and
 * altitude AMSL (editable), the leg into each point, a delete button, and each point's
 * problems under its row.
 */

import { fmtDistance } from "../lib/format";
import { legs, movePoint, pointLabel, pointRole, type Route, removePoint, setAltitude } from "../lib/route";
import { h, setChildren } from "./dom";

export interface PointTableOptions {
  route: Route;
  /** Problems per point index. */
  problems: ReadonlyMap<number, string[]>;
  selected: number | null;
  editable: boolean;
  edit: (change: (r: Route) => Route) => void;
}

/** The id of the altitude field of point `i`, so the map can focus it. */
export function altitudeFieldId(i: number): string {
  return `nd-alt-${i}`;
}

function legText(horizontalM: number, climbM: number): string {
  const climb = Math.abs(climbM) >= 0.5 ? ` ${climbM > 0 ? "↑" : "↓"}${Math.abs(climbM).toFixed(0)} m` : "";
  return `${fmtDistance(horizontalM)}${climb}`;
}

export function drawPointTable(body: HTMLElement, o: PointTableOptions): void {
  const { route, edit } = o;
  const legList = legs(route);
  const coord = (i: number, key: "lat" | "lon", label: string) => {
    const el = h("input", {
      type: "number",
      step: "0.000001",
      value: route[i][key].toFixed(7),
      "aria-label": `${label} of point ${i + 1}`,
    });
    el.disabled = !o.editable;
    el.addEventListener("change", () => {
      const p = route[i];
      const v = Number(el.value);
      edit((r) => movePoint(r, i, key === "lat" ? v : p.lat, key === "lon" ? v : p.lon));
    });
    return el;
  };
  const rows = route.map((p, i) => {
    const alt = h("input", {
      id: altitudeFieldId(i),
      type: "number",
      step: "0.5",
      value: p.alt_amsl.toFixed(1),
      "aria-label": `Altitude of point ${i + 1} (m AMSL)`,
    });
    alt.disabled = !o.editable;
    alt.addEventListener("change", () => edit((r) => setAltitude(r, i, Number(alt.value))));
    const del = h(
      "button",
      {
        type: "button",
        class: "btn",
        "aria-label": `Delete point ${i + 1}`,
        onclick: () => edit((r) => removePoint(r, i)),
      },
      "✕",
    );
    del.disabled = !o.editable;
    const leg = i > 0 ? legList[i - 1] : null;
    const problems = o.problems.get(i);
    return [
      h(
        "tr",
        {
          class: `${problems ? "invalid" : ""} ${o.selected === i ? "selected" : ""}`,
          "data-point": i + 1,
          title: pointLabel(route, i),
        },
        h("td", {}, `${i + 1}`, h("div", { class: "muted" }, pointRole(route, i))),
        h("td", {}, coord(i, "lat", "Latitude")),
        h("td", {}, coord(i, "lon", "Longitude")),
        h("td", {}, alt),
        h("td", {}, leg ? legText(leg.horizontalM, leg.climbM) : ""),
        h("td", {}, del),
      ),
      problems ? h("tr", { class: "invalid" }, h("td", { colspan: 6, class: "problem" }, problems.join("; "))) : null,
    ];
  });
  setChildren(body, ...rows.flat());
}
