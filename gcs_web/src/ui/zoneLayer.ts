/**
 * Zones and obstacles on a map, under the route; the outline of a zone being drawn; and the
 * outline of a zone being edited, with a handle on each corner (a circle: its centre and a
 * point of its edge) to drag with Leaflet's own marker dragging.
 */

import L from "leaflet";
import type { ZoneOut } from "../generated/contracts";
import { reproject } from "../lib/geo";
import { moveCentre, moveVertex, radiusThrough, ZONE_COLOURS, type ZoneGeometry, zoneTitle } from "../lib/zones";

function handleIcon(kind: "corner" | "centre" | "radius"): L.DivIcon {
  return L.divIcon({
    className: "",
    html: `<div class="zone-handle zone-handle-${kind}"></div>`,
    iconSize: [14, 14],
    iconAnchor: [7, 7],
  });
}

function shapeOf(g: ZoneGeometry, style: L.PathOptions): L.Polygon | L.Circle {
  return g.type === "polygon"
    ? L.polygon(
        g.vertices.map((v) => [v.lat, v.lon] as [number, number]),
        style,
      )
    : L.circle([g.center.lat, g.center.lon], { ...style, radius: g.radius_m });
}

export class ZoneLayer {
  private readonly group = L.layerGroup();
  private readonly draft = L.layerGroup();
  private readonly editor = L.layerGroup();
  /** Asked on a click on a zone: true when it took the click (the zone is selected, no route point). */
  onSelect: ((zoneId: number) => boolean) | null = null;

  constructor(map: L.Map) {
    this.group.addTo(map);
    this.draft.addTo(map);
    this.editor.addTo(map);
  }

  /**
   * The stored zones; `selected` is outlined, and left out while `editing` (the editor draws it).
   * Keep-in areas go first, under the rest: an operating area drawn last would cover the zones
   * inside it and take their hovers and clicks.
   */
  show(zones: readonly ZoneOut[], selected: number | null = null, editing = false): void {
    this.group.clearLayers();
    const keepInFirst = [...zones].sort((a, b) => Number(b.kind === "keep_in") - Number(a.kind === "keep_in"));
    for (const zone of keepInFirst) {
      if (editing && zone.id === selected) continue;
      const style: L.PathOptions = {
        color: ZONE_COLOURS[zone.kind],
        weight: zone.id === selected ? 4 : 2,
        fillOpacity: zone.kind === "keep_in" ? 0.04 : 0.18,
        dashArray: zone.kind === "keep_in" ? "8 6" : undefined,
        className: `zone zone-${zone.kind}${zone.id === selected ? " zone-selected" : ""}`,
        interactive: true,
        bubblingMouseEvents: true, // a click on a zone still adds a route point there, unless onSelect takes it
      };
      const shape = shapeOf(zone.geometry, style);
      shape.bindTooltip(zoneTitle(zone), { sticky: true });
      shape.on("click", (e: L.LeafletMouseEvent) => {
        if (this.onSelect?.(zone.id)) L.DomEvent.stopPropagation(e);
      });
      shape.addTo(this.group);
      shape.getElement()?.setAttribute("data-zone", String(zone.id));
    }
  }

  /** The corners clicked so far of a zone being drawn. */
  showDraft(corners: readonly L.LatLngExpression[]): void {
    this.draft.clearLayers();
    if (corners.length === 0) return;
    const style = { color: "#c62828", weight: 2, dashArray: "4 4", className: "zone-draft", interactive: false };
    (corners.length > 2 ? L.polygon([...corners], style) : L.polyline([...corners], style)).addTo(this.draft);
  }

  /**
   * The outline of the zone being edited and its handles; `onChange` gets the outline after
   * each drag (while dragging too). Null clears the editor.
   */
  showEditor(geometry: ZoneGeometry | null, onChange: (g: ZoneGeometry) => void = () => {}): void {
    this.editor.clearLayers();
    if (!geometry) return;
    let g = geometry;
    const style: L.PathOptions = { color: "#f5a623", weight: 3, className: "zone-edit", interactive: false };
    const outline = shapeOf(g, style).addTo(this.editor);
    const handle = (at: L.LatLngExpression, kind: "corner" | "centre" | "radius", title: string): L.Marker =>
      L.marker(at, { icon: handleIcon(kind), draggable: true, title, alt: title, keyboard: false }).addTo(this.editor);
    const changed = (next: ZoneGeometry): void => {
      g = next;
      if (g.type === "polygon" && outline instanceof L.Polygon)
        outline.setLatLngs(g.vertices.map((v) => [v.lat, v.lon] as [number, number]));
      else if (g.type === "circle" && outline instanceof L.Circle) {
        outline.setLatLng([g.center.lat, g.center.lon]);
        outline.setRadius(g.radius_m);
      }
      onChange(g);
    };
    if (g.type === "polygon") {
      g.vertices.forEach((v, i) => {
        const m = handle([v.lat, v.lon], "corner", `Zone corner ${i + 1}`);
        m.on("drag dragend", () => {
          if (g.type !== "polygon") return;
          const ll = m.getLatLng();
          changed(moveVertex(g, i, { lat: ll.lat, lon: ll.lng }));
        });
      });
      return;
    }
    const edgeOf = (c: ZoneGeometry): [number, number] => {
      if (c.type !== "circle") return [0, 0];
      const p = reproject(c.center, 0, c.radius_m);
      return [p.lat, p.lon];
    };
    const centre = handle([g.center.lat, g.center.lon], "centre", "Zone centre");
    const edge = handle(edgeOf(g), "radius", "Zone radius");
    centre.on("drag dragend", () => {
      if (g.type !== "circle") return;
      const ll = centre.getLatLng();
      changed(moveCentre(g, { lat: ll.lat, lon: ll.lng }));
      edge.setLatLng(edgeOf(g));
    });
    edge.on("drag dragend", () => {
      if (g.type !== "circle") return;
      const ll = edge.getLatLng();
      changed(radiusThrough(g, { lat: ll.lat, lon: ll.lng }));
    });
  }

  destroy(): void {
    this.group.remove();
    this.draft.remove();
    this.editor.remove();
  }
}
