/**
 * The airspace panel of the route editor: draw a zone on the map (click its corners),
 * save it, import a QGroundControl fence (.plan) and export the stored one.
 */

import type L from "leaflet";
import { endpoints } from "../api/endpoints";
import type { AppContext } from "../app";
import type { GeoPoint, ZoneKind, ZoneOut } from "../generated/contracts";
import { polygonZone } from "../lib/zones";
import { h, setChildren } from "./dom";
import type { ZoneLayer } from "./zoneLayer";

export class ZonePanel {
  readonly el: HTMLElement;
  zones: ZoneOut[] = [];
  private corners: L.LatLng[] = [];
  private drawing = false;
  private readonly nameInput = h("input", { id: "zone-name", type: "text", maxlength: "128" });
  private readonly kindSel = h(
    "select",
    { id: "zone-kind" },
    h("option", { value: "keep_out" }, "keep-out zone"),
    h("option", { value: "obstacle" }, "obstacle"),
    h("option", { value: "keep_in" }, "keep-in area"),
  );
  private readonly floorInput = h("input", { id: "zone-floor", type: "number", step: "1", value: "0" });
  private readonly ceilingInput = h("input", { id: "zone-ceiling", type: "number", step: "1", value: "300" });
  private readonly drawBtn = h("button", { type: "button", class: "btn" }, "Draw zone");
  private readonly saveBtn = h("button", { type: "button", class: "btn primary", disabled: true }, "Save zone");
  private readonly status = h("div", { class: "muted", role: "status", "aria-label": "Zone drawing" });

  constructor(
    private readonly ctx: AppContext,
    private readonly layer: ZoneLayer,
    /** Called with the mission of an imported .plan that has one. */
    private readonly onRoute: (points: GeoPoint[]) => void,
  ) {
    const fenceInput = h("input", { type: "file", accept: ".plan,.json,application/json", id: "zone-fence" });
    fenceInput.addEventListener("change", () => void this.importFence(fenceInput));
    this.drawBtn.addEventListener("click", () => this.toggleDrawing());
    this.saveBtn.addEventListener("click", () => void this.save());
    this.el = h(
      "details",
      { class: "zones" },
      h("summary", {}, "Airspace: zones and obstacles"),
      ctx.canAct
        ? h(
            "div",
            {},
            h("div", { class: "field" }, h("label", { for: "zone-name" }, "Zone name"), this.nameInput),
            h("div", { class: "field" }, h("label", { for: "zone-kind" }, "Zone kind"), this.kindSel),
            h("div", { class: "field" }, h("label", { for: "zone-floor" }, "Zone floor (m AMSL)"), this.floorInput),
            h(
              "div",
              { class: "field" },
              h("label", { for: "zone-ceiling" }, "Zone ceiling (m AMSL)"),
              this.ceilingInput,
            ),
            h("div", { class: "row" }, this.drawBtn, this.saveBtn),
            this.status,
            h("div", { class: "field" }, h("label", { for: "zone-fence" }, "Import a fence (.plan)"), fenceInput),
          )
        : null,
      h("a", { href: endpoints.fencePlan, download: "fence.plan" }, "Export the fence (.plan)"),
    );
  }

  async load(): Promise<void> {
    this.zones = (await endpoints.zones(this.ctx.api)).items;
    this.layer.show(this.zones);
  }

  /** Takes the map click as a corner while a zone is drawn; false when it is not. */
  click(at: L.LatLng): boolean {
    if (!this.drawing) return false;
    this.corners.push(at);
    this.redraw();
    return true;
  }

  private toggleDrawing(): void {
    this.drawing = !this.drawing;
    this.corners = [];
    this.redraw();
  }

  private redraw(): void {
    this.layer.showDraft(this.corners);
    this.drawBtn.textContent = this.drawing ? "Cancel drawing" : "Draw zone";
    this.saveBtn.disabled = !this.drawing || this.corners.length < 3;
    setChildren(
      this.status,
      this.drawing ? `Click the map to place the zone's corners: ${this.corners.length} so far.` : "",
    );
  }

  private async save(): Promise<void> {
    try {
      const body = polygonZone(
        this.nameInput.value,
        this.kindSel.value as ZoneKind,
        Number(this.floorInput.value),
        Number(this.ceilingInput.value),
        this.corners.map((c) => ({ lat: c.lat, lon: c.lng })),
      );
      await endpoints.createZone(this.ctx.api, body);
      this.drawing = false;
      this.corners = [];
      this.nameInput.value = "";
      this.redraw();
      await this.load();
      setChildren(this.status, `Saved zone ${body.name}.`);
    } catch (err) {
      setChildren(this.status, h("span", { class: "problem" }, err instanceof Error ? err.message : String(err)));
    }
  }

  private async importFence(input: HTMLInputElement): Promise<void> {
    const file = input.files?.[0];
    if (!file) return;
    try {
      let doc: unknown;
      try {
        doc = JSON.parse(await file.text());
      } catch {
        throw new Error("not a JSON file");
      }
      const imported = await endpoints.importFence(this.ctx.api, doc);
      await this.load();
      setChildren(this.status, `${file.name}: ${imported.zones.length} fence zones stored.`);
      if (imported.route) this.onRoute(imported.route.points);
    } catch (err) {
      setChildren(
        this.status,
        h("span", { class: "problem" }, `${file.name}: ${err instanceof Error ? err.message : String(err)}`),
      );
    }
    input.value = "";
  }
}
