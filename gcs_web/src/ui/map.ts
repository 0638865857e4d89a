/**
 * The base map every screen uses: tiles from the configured URL when there is one,
 * otherwise (or when tiles fail to load) a plain background with a lat/lon grid.
 * Always a metric scale and a readout of the coordinates under the pointer. The GCS
 * serves tiles itself from a local MBTiles file when one is configured (offline sites).
 */

import L from "leaflet";
import "leaflet/dist/leaflet.css";
import type { UiConfig } from "../api/types";
import { fmtLatLon } from "../lib/format";
import { gridSpacingDeg } from "../lib/grid";

/** A canvas grid of meridians and parallels, spacing chosen for the zoom (labels: GridLabels). */
class GridLayer extends L.GridLayer {
  override createTile(coords: L.Coords): HTMLCanvasElement {
    const size = this.getTileSize();
    const canvas = document.createElement("canvas");
    canvas.width = size.x;
    canvas.height = size.y;
    const ctx = canvas.getContext("2d");
    const map = (this as unknown as { _map: L.Map | undefined })._map;
    if (!ctx || !map) return canvas;
    const nwPx = L.point(coords.x * size.x, coords.y * size.y);
    const nw = map.unproject(nwPx, coords.z);
    const se = map.unproject(nwPx.add(size), coords.z);
    const step = gridSpacingDeg(coords.z, size.x);
    ctx.strokeStyle = "rgba(90, 105, 120, 0.35)";
    ctx.lineWidth = 1;
    for (let lon = Math.ceil(nw.lng / step) * step; lon <= se.lng; lon += step) {
      const x = Math.round(map.project(L.latLng(nw.lat, lon), coords.z).x - nwPx.x) + 0.5;
      ctx.beginPath();
      ctx.moveTo(x, 0);
      ctx.lineTo(x, size.y);
      ctx.stroke();
    }
    for (let lat = Math.ceil(se.lat / step) * step; lat <= nw.lat; lat += step) {
      const y = Math.round(map.project(L.latLng(lat, nw.lng), coords.z).y - nwPx.y) + 0.5;
      ctx.beginPath();
      ctx.moveTo(0, y);
      ctx.lineTo(size.x, y);
      ctx.stroke();
    }
    return canvas;
  }
}

/** The grid's coordinates along the top and left edges of the view, redrawn as it moves. */
class GridLabels {
  private readonly el: HTMLElement;

  constructor(private readonly map: L.Map) {
    this.el = L.DomUtil.create("div", "grid-labels", map.getContainer());
    this.el.setAttribute("aria-hidden", "true");
    map.on("move zoom resize", () => this.draw());
    this.draw();
  }

  private draw(): void {
    const map = this.map;
    const bounds = map.getBounds();
    const step = gridSpacingDeg(map.getZoom());
    const decimals = Math.max(0, -Math.floor(Math.log10(step)));
    const labels: HTMLElement[] = [];
    for (let lon = Math.ceil(bounds.getWest() / step) * step; lon <= bounds.getEast(); lon += step) {
      const x = map.latLngToContainerPoint([bounds.getNorth(), lon]).x;
      const span = L.DomUtil.create("span", "grid-label");
      span.textContent = `${lon.toFixed(decimals)}°`;
      span.style.left = `${x + 3}px`;
      span.style.top = "2px";
      labels.push(span);
    }
    for (let lat = Math.ceil(bounds.getSouth() / step) * step; lat <= bounds.getNorth(); lat += step) {
      const y = map.latLngToContainerPoint([lat, bounds.getWest()]).y;
      const span = L.DomUtil.create("span", "grid-label");
      span.textContent = `${lat.toFixed(decimals)}°`;
      span.style.left = "50px";
      span.style.top = `${y - 14}px`;
      labels.push(span);
    }
    this.el.replaceChildren(...labels);
  }
}

class CoordinateReadout extends L.Control {
  override onAdd(map: L.Map): HTMLElement {
    const el = L.DomUtil.create("div", "coord-readout");
    el.setAttribute("aria-label", "Pointer coordinates");
    el.textContent = "move the pointer over the map";
    map.on("mousemove", (e: L.LeafletMouseEvent) => {
      el.textContent = fmtLatLon(e.latlng.lat, e.latlng.lng);
    });
    return el;
  }
}

function escapeHtml(text: string): string {
  const span = document.createElement("span");
  span.textContent = text;
  return span.innerHTML;
}

/** A map centred on `centre` (close in), or the whole world until a screen frames its content. */
export function createBaseMap(el: HTMLElement, config: UiConfig, centre?: [number, number]): L.Map {
  const tileUrl = config.map_tile_url || null;
  const map = L.map(el, { zoomControl: true, attributionControl: !!tileUrl, maxZoom: 21 });
  map.setView(centre ?? [0, 0], centre ? 16 : 3);
  const grid = new GridLayer({ tileSize: 256, maxZoom: 21 });
  if (tileUrl) {
    const tiles = L.tileLayer(tileUrl, {
      maxZoom: 21,
      maxNativeZoom: config.map_max_native_zoom,
      // Leaflet writes attribution as HTML; the MBTiles file's text is shown as text.
      attribution: escapeHtml(config.map_attribution),
    });
    // Offline or a wrong URL: fall back to the grid rather than a grey void.
    tiles.once("tileerror", () => {
      el.classList.add("no-tiles");
      grid.addTo(map);
      new GridLabels(map);
    });
    tiles.addTo(map);
  } else {
    el.classList.add("no-tiles");
    grid.addTo(map);
    new GridLabels(map);
  }
  L.control.scale({ metric: true, imperial: false, maxWidth: 160 }).addTo(map);
  new CoordinateReadout({ position: "bottomright" }).addTo(map);
  return map;
}
