/**
 * The airspace panel of the route editor: draw a zone on the map (click its corners),
 * save it, import a QGroundControl fence (.plan) and export the stored one; the list of
 * stored zones, where one is selected (or picked on the map: *Pick a zone on the map*, then
 * a click on it), and an operator edits its fields and drags its outline, saves it, or
 * deletes it after a confirmation. Viewers see the list and each zone's details, and no
 * control. Outside drawing and picking, a click on a zone adds a route point there.
 */

import type L from "leaflet";
import { endpoints } from "../api/endpoints";
import type { AppContext } from "../app";
import type { GeoPoint, ZoneKind, ZoneOut } from "../generated/contracts";
import { draftOf, polygonZone, type ZoneDraft, type ZoneGeometry, zoneBody, zoneTitle } from "../lib/zones";
import { h, setChildren } from "./dom";
import type { ZoneLayer } from "./zoneLayer";

function kindOptions(): HTMLOptionElement[] {
  return [
    h("option", { value: "keep_out" }, "keep-out zone"),
    h("option", { value: "obstacle" }, "obstacle"),
    h("option", { value: "keep_in" }, "keep-in area"),
  ];
}

function errorText(err: unknown): string {
  return err instanceof Error ? err.message : String(err);
}

function when(iso: string | null, none: string): string {
  return iso ? new Date(iso).toLocaleString() : none;
}

export class ZonePanel {
  readonly el: HTMLDetailsElement;
  zones: ZoneOut[] = [];
  private corners: L.LatLng[] = [];
  private drawing = false;
  /** The next click on the map picks the zone under it. */
  private picking = false;
  /** The zone selected in the list or on the map, and (operators) its draft outline. */
  private selected: number | null = null;
  private geometry: ZoneGeometry | null = null;
  private readonly nameInput = h("input", { id: "zone-name", type: "text", maxlength: "128" });
  private readonly kindSel = h("select", { id: "zone-kind" }, ...kindOptions());
  private readonly floorInput = h("input", { id: "zone-floor", type: "number", step: "1", value: "0" });
  private readonly ceilingInput = h("input", { id: "zone-ceiling", type: "number", step: "1", value: "300" });
  private readonly drawBtn = h("button", { type: "button", class: "btn" }, "Draw zone");
  private readonly saveBtn = h("button", { type: "button", class: "btn primary", disabled: true }, "Save zone");
  private readonly status = h("div", { class: "muted", role: "status", "aria-label": "Zone drawing" });
  private readonly pickBtn = h("button", { type: "button", class: "btn" }, "Pick a zone on the map");
  private readonly list = h("ul", { class: "zone-list", "aria-label": "Stored zones" });
  private readonly details = h("div", { class: "zone-details", role: "region", "aria-label": "Selected zone" });
  // The editor of the selected zone (operators and admins).
  private readonly edName = h("input", { id: "ze-name", type: "text", maxlength: "128" });
  private readonly edReason = h("input", { id: "ze-reason", type: "text", maxlength: "500" });
  private readonly edKind = h("select", { id: "ze-kind" }, ...kindOptions());
  private readonly edFloor = h("input", { id: "ze-floor", type: "number", step: "1" });
  private readonly edCeiling = h("input", { id: "ze-ceiling", type: "number", step: "1" });
  private readonly edFrom = h("input", { id: "ze-from", type: "datetime-local" });
  private readonly edUntil = h("input", { id: "ze-until", type: "datetime-local" });
  private readonly edRadius = h("input", { id: "ze-radius", type: "number", step: "0.1", min: "0.1" });
  private readonly edRadiusField = h(
    "div",
    { class: "field" },
    h("label", { for: "ze-radius" }, "Radius (m)"),
    this.edRadius,
  );
  private readonly edConfirm = h("div", { class: "row" });
  private readonly edStatus = h("div", { class: "muted", role: "status", "aria-label": "Zone editing" });
  private readonly editor: HTMLElement;

  constructor(
    private readonly ctx: AppContext,
    private readonly layer: ZoneLayer,
    /** Called with the mission of an imported .plan that has one. */
    private readonly onRoute: (points: GeoPoint[]) => void,
    /** Called after the stored zones changed (created, imported, edited, deleted). */
    private readonly onZonesChanged: () => void = () => {},
  ) {
    const fenceInput = h("input", { type: "file", accept: ".plan,.json,application/json", id: "zone-fence" });
    fenceInput.addEventListener("change", () => void this.importFence(fenceInput));
    this.drawBtn.addEventListener("click", () => this.toggleDrawing());
    this.saveBtn.addEventListener("click", () => void this.save());
    this.edRadius.addEventListener("change", () => this.onRadiusTyped());
    this.pickBtn.addEventListener("click", () => this.togglePicking());
    layer.onSelect = (id) => this.selectFromMap(id);
    const field = (id: string, label: string, input: HTMLElement) =>
      h("div", { class: "field" }, h("label", { for: id }, label), input);
    this.editor = h(
      "div",
      { class: "zone-editor", role: "form", "aria-label": "Edit zone" },
      field("ze-name", "Name", this.edName),
      field("ze-reason", "Reason", this.edReason),
      field("ze-kind", "Kind", this.edKind),
      field("ze-floor", "Floor (m AMSL)", this.edFloor),
      field("ze-ceiling", "Ceiling (m AMSL)", this.edCeiling),
      field("ze-from", "Active from (empty: always was)", this.edFrom),
      field("ze-until", "Active until (empty: for good)", this.edUntil),
      this.edRadiusField,
      h("p", { class: "muted" }, "Drag the orange handles on the map to move the outline."),
      h(
        "div",
        { class: "row" },
        h("button", { type: "button", class: "btn primary", onclick: () => void this.saveEdit() }, "Save changes"),
        h("button", { type: "button", class: "btn", onclick: () => this.select(null) }, "Cancel"),
        h("button", { type: "button", class: "btn danger", onclick: () => this.askDelete() }, "Delete zone…"),
      ),
      this.edConfirm,
      this.edStatus,
    );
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
      h("h3", {}, "Stored zones"),
      h("div", { class: "row" }, this.pickBtn),
      this.list,
      this.details,
    );
  }

  async load(): Promise<void> {
    this.zones = (await endpoints.zones(this.ctx.api)).items;
    if (this.selected !== null && !this.zones.some((z) => z.id === this.selected)) this.select(null);
    else this.drawZones();
  }

  /** The stored zones changed here: read them again, then tell the screen. */
  private async reload(): Promise<void> {
    await this.load();
    this.onZonesChanged();
  }

  private editing(): boolean {
    return this.ctx.canAct && this.selected !== null;
  }

  private drawZones(): void {
    this.layer.show(this.zones, this.selected, this.editing());
    setChildren(
      this.list,
      this.zones.length === 0 ? h("li", { class: "muted" }, "No zones stored.") : null,
      ...this.zones.map((z) =>
        h(
          "li",
          {},
          h(
            "button",
            {
              type: "button",
              class: `linkish${z.id === this.selected ? " selected" : ""}`,
              "aria-pressed": z.id === this.selected ? "true" : "false",
              "data-zone": z.id,
              onclick: () => this.select(z.id === this.selected ? null : z.id),
            },
            zoneTitle(z),
          ),
        ),
      ),
    );
  }

  private togglePicking(): void {
    if (this.drawing) this.toggleDrawing();
    this.select(null);
    this.setPicking(!this.picking);
    if (this.picking) setChildren(this.details, h("p", { class: "muted" }, "Click a zone on the map to select it."));
  }

  private setPicking(on: boolean): void {
    this.picking = on;
    this.pickBtn.textContent = on ? "Cancel picking" : "Pick a zone on the map";
  }

  /** A click on a zone on the map while picking selects it (and adds no route point). */
  private selectFromMap(id: number): boolean {
    if (!this.picking) return false;
    this.setPicking(false);
    this.select(id);
    return true;
  }

  /** Select a zone (null: none): its details, and for operators its editor and handles. */
  select(id: number | null): void {
    const zone = this.zones.find((z) => z.id === id) ?? null;
    this.selected = zone?.id ?? null;
    this.geometry = zone && this.ctx.canAct ? draftOf(zone).geometry : null;
    setChildren(this.edConfirm);
    setChildren(this.edStatus);
    if (!zone) {
      setChildren(this.details);
      this.layer.showEditor(null);
      this.drawZones();
      return;
    }
    if (this.ctx.canAct) {
      const d = draftOf(zone);
      this.edName.value = d.name;
      this.edReason.value = d.reason;
      this.edKind.value = d.kind;
      this.edFloor.value = String(d.floor);
      this.edCeiling.value = String(d.ceiling);
      this.edFrom.value = d.activeFrom;
      this.edUntil.value = d.activeUntil;
      this.showRadius();
      setChildren(this.details, h("h3", {}, `Edit zone ${zone.name}`), this.editor);
      this.drawEditor();
    } else {
      setChildren(
        this.details,
        h("h3", {}, zoneTitle(zone)),
        zone.reason ? h("p", {}, zone.reason) : null,
        h(
          "p",
          { class: "muted" },
          `Active from ${when(zone.active_from, "always")} until ${when(zone.active_until, "for good")}.`,
        ),
      );
    }
    this.drawZones();
  }

  private drawEditor(): void {
    this.layer.showEditor(this.geometry, (g) => {
      this.geometry = g;
      this.showRadius();
    });
  }

  private showRadius(): void {
    const g = this.geometry;
    this.edRadiusField.hidden = g?.type !== "circle";
    if (g?.type === "circle") this.edRadius.value = String(g.radius_m);
  }

  private onRadiusTyped(): void {
    const g = this.geometry;
    if (g?.type !== "circle") return;
    this.geometry = { ...g, radius_m: Number(this.edRadius.value) };
    this.drawEditor();
  }

  private draft(): ZoneDraft | null {
    if (!this.geometry) return null;
    return {
      name: this.edName.value,
      reason: this.edReason.value,
      kind: this.edKind.value as ZoneKind,
      floor: this.edFloor.value === "" ? Number.NaN : Number(this.edFloor.value),
      ceiling: this.edCeiling.value === "" ? Number.NaN : Number(this.edCeiling.value),
      activeFrom: this.edFrom.value,
      activeUntil: this.edUntil.value,
      geometry: this.geometry,
    };
  }

  private async saveEdit(): Promise<void> {
    const id = this.selected;
    const draft = this.draft();
    if (id === null || !draft) return;
    try {
      const body = zoneBody(draft);
      await endpoints.updateZone(this.ctx.api, id, body);
      this.select(null);
      await this.reload();
      setChildren(this.details, h("p", { role: "status", "aria-label": "Zone editing" }, `Saved zone ${body.name}.`));
    } catch (err) {
      setChildren(this.edStatus, h("span", { class: "problem" }, errorText(err)));
    }
  }

  private askDelete(): void {
    const zone = this.zones.find((z) => z.id === this.selected);
    if (!zone) return;
    setChildren(
      this.edConfirm,
      h("span", { class: "problem" }, `Delete ${zone.name} for good?`),
      h("button", { type: "button", class: "btn danger", onclick: () => void this.remove(zone) }, "Yes, delete it"),
      h("button", { type: "button", class: "btn", onclick: () => setChildren(this.edConfirm) }, "Keep it"),
    );
  }

  private async remove(zone: ZoneOut): Promise<void> {
    try {
      await endpoints.deleteZone(this.ctx.api, zone.id);
      this.select(null);
      await this.reload();
      setChildren(this.details, h("p", { role: "status", "aria-label": "Zone editing" }, `Deleted zone ${zone.name}.`));
    } catch (err) {
      setChildren(this.edStatus, h("span", { class: "problem" }, errorText(err)));
    }
  }

  /** Takes the map click as a corner while a zone is drawn (or ends a pick that missed); false otherwise. */
  click(at: L.LatLng): boolean {
    if (this.picking) {
      this.setPicking(false);
      setChildren(this.details, h("p", { class: "muted" }, "No zone there: nothing selected."));
      return true;
    }
    if (!this.drawing) return false;
    this.corners.push(at);
    this.redraw();
    return true;
  }

  private toggleDrawing(): void {
    this.setPicking(false);
    this.select(null);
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
      await this.reload();
      setChildren(this.status, `Saved zone ${body.name}.`);
    } catch (err) {
      setChildren(this.status, h("span", { class: "problem" }, errorText(err)));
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
      await this.reload();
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
