/** Zones and obstacles on a map, under the route, and the outline of a zone being drawn. */

import L from "leaflet";
import type { ZoneOut } from "../generated/contracts";
import { ZONE_COLOURS, zoneTitle } from "../lib/zones";

export class ZoneLayer {
  private readonly group = L.layerGroup();
  private readonly draft = L.layerGroup();

  constructor(map: L.Map) {
    this.group.addTo(map);
    this.draft.addTo(map);
  }

  show(zones: readonly ZoneOut[]): void {
    this.group.clearLayers();
    for (const zone of zones) {
      const style: L.PathOptions = {
        color: ZONE_COLOURS[zone.kind],
        weight: 2,
        fillOpacity: zone.kind === "keep_in" ? 0.04 : 0.18,
        dashArray: zone.kind === "keep_in" ? "8 6" : undefined,
        className: `zone zone-${zone.kind}`,
        interactive: true,
        bubblingMouseEvents: true, // a click on a zone still adds a route point there
      };
      const g = zone.geometry;
      const shape =
        g.type === "polygon"
          ? L.polygon(
              g.vertices.map((v) => [v.lat, v.lon] as [number, number]),
              style,
            )
          : L.circle([g.center.lat, g.center.lon], { ...style, radius: g.radius_m });
      shape.bindTooltip(zoneTitle(zone), { sticky: true });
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

  destroy(): void {
    this.group.remove();
    this.draft.remove();
  }
}
