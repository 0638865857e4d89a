/**
 * Dispatch: the queue (registered parcels with a destination pad, most urgent first,
 * then oldest), a proposal from `POST /api/dispatch/plan` with the reason for each
 * choice and for each parcel left over, and Apply, which creates the proposed
 * deliveries the operator kept (all or none) and links to them. Below, the registered
 * destination pads and, for operators and admins, a form to add one. Viewers see the
 * queue and the pads; planning and applying are the operators' (the API's roles).
 */

import { ApiError } from "../api/client";
import { endpoints } from "../api/endpoints";
import type { DispatchPlan, Pad, QueuedParcel } from "../api/types";
import type { AppContext } from "../app";
import {
  applyRequest,
  countOf,
  createdDeliveries,
  explain,
  fmtAge,
  fmtPriority,
  type PlacedRow,
  type PlanView,
  padCreate,
  parcelLoad,
  planView,
  routeSummary,
  type UnplacedGroup,
} from "../lib/dispatch";
import { fmtAltitude, fmtClock, fmtLatLon } from "../lib/format";
import type { Screen } from "../router";
import { h, setChildren, setText } from "../ui/dom";
import { FormFields, input } from "../ui/form";
import { PagedTable } from "../ui/pagedTable";

/** The queue is read again this often (parcels registered elsewhere), ms. */
const QUEUE_REFRESH_MS = 10_000;

/** Every message of an API refusal: the form's and each field's. */
function messages(err: unknown): string[] {
  if (!(err instanceof ApiError)) return [err instanceof Error ? err.message : String(err)];
  const fields = Object.entries(err.errors.fields).map(([f, m]) => `${f}: ${m.join("; ")}`);
  return [...err.errors.form, ...fields];
}

/** A PagedTable over a list the screen already holds (the queue and pads are not paged). */
function localTable<T>(
  label: string,
  columns: string[],
  empty: string,
  items: () => readonly T[],
  row: (item: T) => HTMLElement,
): PagedTable<T> {
  return new PagedTable<T>({
    label,
    columns,
    empty,
    previous: "‹ Previous",
    next: "Next ›",
    fetch: (limit, offset) => Promise.resolve({ items: items().slice(offset, offset + limit), total: items().length }),
    row,
  });
}

/** A titled card (a region named by its title) with its tools on the title's line. */
function card(title: string, tools: (HTMLElement | null)[], ...body: (HTMLElement | null)[]): HTMLElement {
  return h(
    "section",
    { class: "card", "aria-label": title },
    h("div", { class: "row" }, h("h3", {}, title), h("span", { class: "grow" }), ...tools),
    ...body,
  );
}

export class DispatchScreen implements Screen {
  readonly el: HTMLElement;
  private queue: QueuedParcel[] = [];
  private pads: Pad[] = [];
  private readonly queueTable: PagedTable<QueuedParcel>;
  private readonly padTable: PagedTable<Pad>;
  private readonly problem = h("div", { role: "alert", "aria-label": "Dispatch problems" });
  private readonly notice = h("div", { role: "status", "aria-label": "Dispatch notice" });
  private readonly planButton = h("button", { type: "button", class: "btn primary" }, "Plan");
  private readonly proposal = h("section", { class: "card", "aria-label": "Proposal", hidden: true });
  private readonly applyButton = h("button", { type: "button", class: "btn primary" }, "Apply");
  private readonly applyErrors = h("div", { role: "alert", "aria-label": "Apply refused", class: "problem" });
  private readonly padFields = new FormFields();
  /** The proposal on screen: Apply sends exactly its assignments, less those left out. */
  private plan: DispatchPlan | null = null;
  private readonly leftOut = new Set<number>();
  private busy = false;
  private seq = 0;
  private timer: ReturnType<typeof setInterval> | undefined;
  private unsubscribe: (() => void) | null = null;
  private reloadSoon: ReturnType<typeof setTimeout> | undefined;

  constructor(private readonly ctx: AppContext) {
    this.queueTable = localTable(
      "Dispatch queue",
      ["Parcel", "Priority", "Waiting", "Weight", "Destination pad"],
      "no parcel waiting",
      () => this.queue,
      (q) => this.queueRow(q),
    );
    this.padTable = localTable(
      "Destination pads",
      ["Name", "Position", "Altitude AMSL", "Landing"],
      "no pads registered",
      () => this.pads,
      (p) => this.padRow(p),
    );
    this.planButton.addEventListener("click", () => void this.makePlan());
    this.applyButton.addEventListener("click", () => void this.apply());
    this.el = h(
      "div",
      { class: "page dispatch" },
      h("h2", {}, "Dispatch"),
      this.problem,
      this.notice,
      card(
        "Queue",
        [
          ...this.queueTable.controls,
          h("button", { type: "button", class: "btn", onclick: () => void this.load() }, "Refresh"),
          ctx.canAct ? this.planButton : null,
        ],
        ctx.canAct
          ? null
          : h(
              "p",
              { class: "muted", role: "note" },
              "You are logged in as a viewer: planning and applying are disabled.",
            ),
        this.queueTable.table,
      ),
      this.proposal,
      card("Destination pads", this.padTable.controls, this.padTable.table, ctx.canAct ? this.padForm() : null),
    );
  }

  mounted(): void {
    void this.load();
    this.timer = setInterval(() => void this.load(), QUEUE_REFRESH_MS);
    // A delivery created or cancelled anywhere takes its parcel out of the queue or back.
    this.unsubscribe = this.ctx.store.addListener({
      delivery: () => {
        clearTimeout(this.reloadSoon);
        this.reloadSoon = setTimeout(() => void this.load(), 200);
      },
    });
  }

  destroy(): void {
    clearInterval(this.timer);
    clearTimeout(this.reloadSoon);
    this.unsubscribe?.();
    this.seq += 1; // an answer still on its way draws nothing
  }

  private async load(): Promise<void> {
    const seq = ++this.seq;
    try {
      const [queue, pads] = await Promise.all([endpoints.dispatchQueue(this.ctx.api), endpoints.pads(this.ctx.api)]);
      if (seq !== this.seq) return;
      this.queue = queue;
      this.pads = pads;
      setChildren(this.problem);
      await Promise.all([this.queueTable.load(), this.padTable.load()]);
    } catch (err) {
      if (seq !== this.seq) return;
      setChildren(
        this.problem,
        h("p", { class: "card problem" }, `The queue cannot be read: ${messages(err).join("; ")}`),
      );
    }
  }

  private queueRow(q: QueuedParcel): HTMLElement {
    const p = q.parcel;
    return h(
      "tr",
      { "data-parcel": p.tracking_code },
      h("td", {}, h("strong", {}, p.tracking_code), h("div", { class: "muted" }, p.recipient_name)),
      h("td", { "data-field": "priority" }, fmtPriority(p.priority)),
      h("td", { "data-field": "age", title: p.created_at }, fmtAge(p.created_at, Date.now())),
      h("td", { "data-field": "weight" }, `${p.weight_kg} kg`),
      h("td", { "data-field": "pad" }, q.pad.name),
    );
  }

  private padRow(p: Pad): HTMLElement {
    return h(
      "tr",
      { "data-pad": p.name },
      h("td", {}, h("strong", {}, p.name)),
      h("td", {}, fmtLatLon(p.position.lat, p.position.lon)),
      h("td", {}, fmtAltitude(p.position.alt_amsl)),
      h("td", {}, p.has_marker ? "H marker: by vision" : "no marker: by position"),
    );
  }

  private setBusy(busy: boolean): void {
    this.busy = busy;
    this.planButton.disabled = busy;
    this.updateApply();
  }

  private async makePlan(): Promise<void> {
    if (this.busy) return;
    this.setBusy(true);
    setChildren(this.notice);
    try {
      // The queue read with the plan gives each proposed parcel its weight and pad.
      const plan = await endpoints.planDispatch(this.ctx.api);
      await this.load();
      this.plan = plan;
      this.leftOut.clear();
      this.showPlan(planView(plan, this.queue));
    } catch (err) {
      setChildren(this.problem, h("p", { class: "card problem" }, `No plan: ${messages(err).join("; ")}`));
    } finally {
      this.setBusy(false);
    }
  }

  private showPlan(view: PlanView): void {
    this.proposal.hidden = false;
    setChildren(this.applyErrors);
    const placed = view.placed.length
      ? h(
          "table",
          { class: "list", "aria-label": "Proposed deliveries" },
          h("thead", {}, h("tr", {}, ...["Apply", "Parcel", "Vehicle", "Route", "Why"].map((c) => h("th", {}, c)))),
          h("tbody", {}, ...view.placed.map((r) => this.placedRow(r))),
        )
      : h("p", { class: "muted" }, "No parcel can be placed now.");
    const unplaced = view.unplaced.length
      ? [
          h("h4", {}, `Not placed (${countOf(view.unplacedCount, "parcel", "parcels")})`),
          h(
            "ul",
            { class: "unplaced", "aria-label": "Parcels not placed" },
            ...view.unplaced.map((g) => this.unplacedItem(g)),
          ),
        ]
      : [];
    setChildren(
      this.proposal,
      h(
        "div",
        { class: "row" },
        h("h3", {}, "Proposal"),
        h(
          "span",
          { class: "muted" },
          `planned at ${fmtClock(new Date().toISOString())}; nothing is created until you apply`,
        ),
      ),
      placed,
      ...unplaced,
      this.applyErrors,
      h(
        "div",
        { class: "row" },
        h("span", { class: "grow" }),
        h("button", { type: "button", class: "btn", onclick: () => this.discard() }, "Discard"),
        this.applyButton,
      ),
    );
    this.updateApply();
  }

  private placedRow(r: PlacedRow): HTMLElement {
    const a = r.assignment;
    const why = explain(a);
    const keep = input("checkbox", { checked: true, "aria-label": `Apply ${a.tracking_code}` });
    keep.addEventListener("change", () => {
      if (keep.checked) this.leftOut.delete(a.parcel_id);
      else this.leftOut.add(a.parcel_id);
      this.updateApply();
    });
    return h(
      "tr",
      { "data-parcel": a.tracking_code },
      h("td", {}, keep),
      h("td", {}, h("strong", {}, a.tracking_code), h("div", { class: "muted" }, parcelLoad(r.parcel))),
      h("td", { "data-field": "vehicle" }, h("a", { href: `#/live?vehicle=${a.vehicle_id}` }, a.vehicle_name)),
      h("td", { "data-field": "route" }, routeSummary(a)),
      h(
        "td",
        { "data-field": "why" },
        why.headline,
        why.details.length ? h("ul", { class: "facts" }, ...why.details.map((d) => h("li", {}, d))) : null,
      ),
    );
  }

  private unplacedItem(g: UnplacedGroup): HTMLElement {
    return h(
      "li",
      { "data-reason": g.why },
      h("div", { class: "reason" }, g.why),
      h(
        "div",
        { class: "row" },
        ...g.parcels.map((p) =>
          h("span", { class: "chip", "data-parcel": p.trackingCode }, `${p.trackingCode} · ${parcelLoad(p)}`),
        ),
      ),
    );
  }

  private updateApply(): void {
    const body = this.plan ? applyRequest(this.plan, this.leftOut) : null;
    const n = body?.assignments.length ?? 0;
    setText(this.applyButton, n ? `Apply: create ${countOf(n, "delivery", "deliveries")}` : "Apply");
    this.applyButton.disabled = this.busy || n === 0;
  }

  private discard(): void {
    this.plan = null;
    this.leftOut.clear();
    this.proposal.hidden = true;
    setChildren(this.proposal);
  }

  private async apply(): Promise<void> {
    const plan = this.plan;
    const body = plan ? applyRequest(plan, this.leftOut) : null;
    if (!plan || !body || this.busy) return;
    this.setBusy(true);
    setChildren(this.applyErrors);
    try {
      const { delivery_ids: ids } = await endpoints.applyDispatch(this.ctx.api, body);
      const created = createdDeliveries(ids, body, plan);
      this.discard();
      setChildren(
        this.notice,
        h(
          "div",
          { class: "card" },
          h(
            "p",
            {},
            `Created ${countOf(ids.length, "planned delivery", "planned deliveries")}; start each from its view.`,
          ),
          h(
            "ul",
            { "aria-label": "Created deliveries" },
            ...created.map((c) =>
              h("li", {}, h("a", { href: `#/deliveries/${c.id}` }, `Delivery #${c.id}`), c.what ? ` · ${c.what}` : ""),
            ),
          ),
          h("a", { href: "#/live" }, "Open the live map"),
        ),
      );
      await this.load();
    } catch (err) {
      // All or none: nothing was created; the proposal stays for the operator to plan again.
      setChildren(
        this.applyErrors,
        h("p", {}, "No delivery was created: "),
        ...messages(err).map((m) => h("p", {}, m)),
      );
    } finally {
      this.setBusy(false);
    }
  }

  private padForm(): HTMLElement {
    const f = this.padFields;
    const num = (attrs: Record<string, string | number>) => input("number", { step: "any", ...attrs });
    const marker = input("checkbox", { checked: true });
    const submit = h("button", { type: "submit", class: "btn primary" }, "Add pad");
    const form = h(
      "form",
      { class: "grid", "aria-label": "Add a destination pad", novalidate: true },
      f.field("name", "Pad name", input("text", { autocomplete: "off" })),
      f.field("position.lat", "Latitude (°)", num({ min: -90, max: 90 })),
      f.field("position.lon", "Longitude (°)", num({ min: -180, max: 180 })),
      f.field("position.alt_amsl", "Altitude AMSL (m)", num({})),
      f.field("has_marker", "H marker on the pad", marker, "land by vision; else by position"),
      h("div", { class: "field" }, h("span", {}, " "), submit),
    );
    form.addEventListener("submit", async (e) => {
      e.preventDefault();
      submit.disabled = true;
      try {
        const pad = await endpoints.createPad(
          this.ctx.api,
          padCreate((name) => f.value(name), marker.checked),
        );
        f.clear();
        form.reset();
        setChildren(this.notice, h("p", { class: "card" }, `Registered pad ${pad.name}.`));
        await this.load();
      } catch (err) {
        f.show(err instanceof ApiError ? err.errors : { fields: {}, form: messages(err) });
      } finally {
        submit.disabled = false;
      }
    });
    return h("div", {}, h("h4", {}, "Add a destination pad"), f.errors, form);
  }
}
