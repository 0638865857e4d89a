/** A delivery route on the map: the path and its numbered points, plus the vehicle's home pad. */

import L from "leaflet";
import type { GeoPoint } from "../generated/contracts";
import { pointRole } from "../lib/route";

export function pointIcon(index: number, role: string, extra = ""): L.DivIcon {
  return L.divIcon({
    className: "",
    html: `<div class="pt-icon ${role} ${extra}">${index + 1}</div>`,
    iconSize: [24, 24],
    iconAnchor: [12, 12],
  });
}

export function homeIcon(): L.DivIcon {
  return L.divIcon({ className: "", html: '<div class="home-icon">H</div>', iconSize: [24, 24], iconAnchor: [12, 12] });
}

export function pointTitle(points: readonly GeoPoint[], i: number): string {
  const role = pointRole(points, i);
  return `Point ${i + 1} (${role}), ${points[i].alt_amsl.toFixed(1)} m AMSL`;
}

export class RouteLayer {
  private readonly group = L.layerGroup();

  constructor(map: L.Map) {
    this.group.addTo(map);
  }

  show(points: readonly GeoPoint[], home: GeoPoint | null, label = ""): void {
    this.group.clearLayers();
    if (points.length > 1) {
      L.polyline(
        points.map((p) => [p.lat, p.lon] as [number, number]),
        { color: "#1f5fbf", weight: 3, dashArray: "6 6", opacity: 0.85, interactive: false },
      ).addTo(this.group);
    }
    points.forEach((p, i) => {
      L.marker([p.lat, p.lon], {
        icon: pointIcon(i, pointRole(points, i)),
        title: `${label}${pointTitle(points, i)}`,
        alt: pointTitle(points, i),
        keyboard: false,
      }).addTo(this.group);
    });
    if (home) {
      L.marker([home.lat, home.lon], {
        icon: homeIcon(),
        title: `${label}Home pad`,
        alt: "Home pad",
        keyboard: false,
      }).addTo(this.group);
    }
  }

  bounds(): L.LatLngBounds | null {
    const pts: L.LatLng[] = [];
    this.group.eachLayer((l) => {
      if (l instanceof L.Marker) pts.push(l.getLatLng());
    });
    return pts.length ? L.latLngBounds(pts) : null;
  }

  clear(): void {
    this.group.clearLayers();
  }

  destroy(): void {
    this.group.remove();
  }
}
