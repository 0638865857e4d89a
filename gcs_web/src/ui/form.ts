/**
 * Labelled form fields with an error slot each, filled from the API's 422 answer so
 * every problem appears next to its field (and anything unmatched above the form).
 */

import type { FieldErrors } from "../lib/apiErrors";
import { h, setChildren, uid } from "./dom";

type Control = HTMLInputElement | HTMLSelectElement | HTMLTextAreaElement;

interface FieldSlot {
  wrap: HTMLElement;
  control: Control;
  error: HTMLElement;
  label: string;
}

export class FormFields {
  readonly errors: HTMLElement = h("div", { class: "form-errors", role: "alert" });
  private readonly slots = new Map<string, FieldSlot>();

  field(name: string, label: string, control: Control, help?: string): HTMLElement {
    const id = uid(name);
    const errorId = `${id}-error`;
    control.id = id;
    control.name = name;
    control.setAttribute("aria-describedby", errorId);
    const error = h("div", { class: "error", id: errorId });
    const wrap = h(
      "div",
      { class: "field" },
      h("label", { for: id }, label),
      control,
      help ? h("small", { class: "muted" }, help) : null,
      error,
    );
    this.slots.set(name, { wrap, control, error, label });
    return wrap;
  }

  control(name: string): Control {
    const slot = this.slots.get(name);
    if (!slot) throw new Error(`no field ${name}`);
    return slot.control;
  }

  value(name: string): string {
    return this.control(name).value.trim();
  }

  clear(): void {
    setChildren(this.errors);
    for (const slot of this.slots.values()) {
      slot.wrap.classList.remove("invalid");
      slot.control.removeAttribute("aria-invalid");
      setChildren(slot.error);
    }
  }

  show(errs: FieldErrors): void {
    this.clear();
    const loose: string[] = [...errs.form];
    for (const [path, messages] of Object.entries(errs.fields)) {
      const slot = this.slots.get(path) ?? this.slots.get(path.split(".")[0]);
      if (!slot) {
        loose.push(`${path}: ${messages.join("; ")}`);
        continue;
      }
      slot.wrap.classList.add("invalid");
      slot.control.setAttribute("aria-invalid", "true");
      slot.error.append(...messages.map((m) => h("div", {}, m)));
    }
    setChildren(this.errors, ...loose.map((m) => h("div", {}, m)));
    const first = [...this.slots.values()].find((s) => s.wrap.classList.contains("invalid"));
    first?.control.focus();
  }
}

export function input(type: string, attrs: Record<string, string | number | boolean> = {}): HTMLInputElement {
  return h("input", { type, ...attrs });
}
