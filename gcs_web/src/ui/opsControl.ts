/**
 * An admin's control of one vehicle's operational status on the fleet screen: put it into
 * maintenance with a reason, or make it available again. The GCS decides; what it refuses
 * is shown here, next to the control, in its own words.
 */

import type { OpsStatus, OpsStatusUpdate } from "../generated/contracts";
import type { FieldErrors } from "../lib/apiErrors";
import { h, setChildren, uid } from "./dom";

/** Sends the change; the API's errors when it was refused, null when it was done. */
export type OpsSubmit = (update: OpsStatusUpdate) => Promise<FieldErrors | null>;

export class OpsControl {
  readonly el = h("div", { class: "ops-control" });
  private readonly body = h("div", { class: "row" });
  private readonly errors = h("div", { class: "error", role: "alert", hidden: true });
  private ops: OpsStatus | null = null;
  private editing = false;
  private busy = false;

  constructor(
    private readonly name: string,
    private readonly submit: OpsSubmit,
  ) {
    this.el.append(this.body, this.errors);
  }

  /** The vehicle's status as last read; redraws unless the admin is typing a reason. */
  update(ops: OpsStatus): void {
    if (ops === this.ops) return;
    this.ops = ops;
    if (!this.editing) this.render();
  }

  private render(): void {
    if (this.editing) {
      this.renderForm();
      return;
    }
    const button =
      this.ops === "maintenance"
        ? h(
            "button",
            {
              type: "button",
              class: "btn",
              "aria-label": `Make ${this.name} available`,
              onclick: () => void this.send({ status: "available", reason: "" }),
            },
            "Make available",
          )
        : h(
            "button",
            {
              type: "button",
              class: "btn",
              "aria-label": `Put ${this.name} into maintenance`,
              onclick: () => {
                this.editing = true;
                this.showErrors(null);
                this.render();
              },
            },
            "Maintenance…",
          );
    button.disabled = this.busy;
    setChildren(this.body, button);
  }

  private renderForm(): void {
    const id = uid("ops-reason");
    const reason = h("input", {
      type: "text",
      id,
      maxlength: 500,
      placeholder: "reason, e.g. motor 3 vibration",
      "aria-label": `Maintenance reason for ${this.name}`,
      "aria-describedby": `${id}-error`,
    });
    this.errors.id = `${id}-error`;
    const save = h("button", { type: "submit", class: "btn primary" }, "Set maintenance");
    const cancel = h(
      "button",
      {
        type: "button",
        class: "btn",
        onclick: () => {
          this.editing = false;
          this.showErrors(null);
          this.render();
        },
      },
      "Cancel",
    );
    const form = h(
      "form",
      { class: "row", "aria-label": `Maintenance of ${this.name}`, novalidate: true },
      reason,
      save,
      cancel,
    );
    form.addEventListener("submit", (e) => {
      e.preventDefault();
      void this.send({ status: "maintenance", reason: reason.value.trim() });
    });
    setChildren(this.body, form);
    reason.focus();
  }

  private async send(update: OpsStatusUpdate): Promise<void> {
    if (this.busy) return;
    this.busy = true;
    const buttons = [...this.body.querySelectorAll("button")];
    for (const b of buttons) b.disabled = true;
    let errors: FieldErrors | null;
    try {
      errors = await this.submit(update);
    } catch (err) {
      errors = { fields: {}, form: [err instanceof Error ? err.message : String(err)] };
    } finally {
      this.busy = false;
    }
    this.showErrors(errors);
    if (!errors) {
      // The answer carries the new status; the fleet list refreshes it as well.
      this.editing = false;
      this.ops = update.status;
      this.render();
      return;
    }
    for (const b of buttons) b.disabled = false;
    const reason = this.body.querySelector("input");
    if (reason) {
      reason.setAttribute("aria-invalid", "true");
      reason.focus();
    }
  }

  private showErrors(errors: FieldErrors | null): void {
    this.errors.hidden = !errors;
    if (!errors) {
      setChildren(this.errors);
      return;
    }
    const messages = [
      ...errors.form,
      ...Object.entries(errors.fields).map(([field, m]) =>
        field === "reason" ? m.join("; ") : `${field}: ${m.join("; ")}`,
      ),
    ];
    setChildren(this.errors, ...messages.map((m) => h("div", {}, m)));
  }
}
