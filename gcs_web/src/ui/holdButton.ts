/**
 * A button that acts only when held: pointer or Space/Enter kept down for `holdMs`.
 * A click or a tap does nothing but show the hint, so a stray click cannot land or
 * abort a vehicle.
 */

import { h, setText } from "./dom";

export interface HoldButtonOptions {
  label: string;
  className: string;
  holdMs: number;
  shortcut?: string;
  onConfirm: () => void;
}

export class HoldButton {
  readonly el: HTMLButtonElement;
  private readonly fill: HTMLSpanElement;
  private readonly hint: HTMLSpanElement;
  private started: number | null = null;
  private raf = 0;
  private readonly idleHint: string;

  constructor(private readonly opts: HoldButtonOptions) {
    this.fill = h("span", { class: "fill" });
    const seconds = (opts.holdMs / 1000).toFixed(opts.holdMs % 1000 ? 1 : 0);
    this.idleHint = `hold ${seconds} s${opts.shortcut ? ` · key ${opts.shortcut.toUpperCase()}` : ""}`;
    this.hint = h("span", { class: "hint" }, this.idleHint);
    this.el = h(
      "button",
      {
        type: "button",
        class: `confirm-btn ${opts.className}`,
        "aria-label": opts.label,
        "aria-keyshortcuts": opts.shortcut ? opts.shortcut.toUpperCase() : null,
      },
      this.fill,
      h("span", { class: "text" }, opts.label),
      this.hint,
    );
    this.el.addEventListener("pointerdown", (e) => {
      if (e.button !== 0) return;
      this.el.setPointerCapture?.(e.pointerId);
      this.begin();
    });
    for (const ev of ["pointerup", "pointercancel", "lostpointercapture"]) {
      this.el.addEventListener(ev, () => this.cancel());
    }
    this.el.addEventListener("keydown", (e) => {
      if (e.key !== " " && e.key !== "Enter") return;
      e.preventDefault();
      if (!e.repeat) this.begin();
    });
    this.el.addEventListener("keyup", (e) => {
      if (e.key === " " || e.key === "Enter") this.cancel();
    });
    // A plain click (mouse or assistive technology) only explains how to confirm.
    this.el.addEventListener("click", (e) => e.preventDefault());
  }

  setEnabled(enabled: boolean, reason: string | null): void {
    this.el.disabled = !enabled;
    this.el.title = enabled ? `${this.opts.label}: ${this.idleHint}` : (reason ?? "");
    if (!enabled) this.cancel();
  }

  private begin(): void {
    if (this.el.disabled || this.started !== null) return;
    this.started = performance.now();
    this.el.classList.add("arming");
    setText(this.hint, "keep holding…");
    const step = () => {
      if (this.started === null) return;
      const f = Math.min(1, (performance.now() - this.started) / this.opts.holdMs);
      this.fill.style.width = `${f * 100}%`;
      if (f >= 1) {
        this.reset();
        this.opts.onConfirm();
        return;
      }
      this.raf = requestAnimationFrame(step);
    };
    this.raf = requestAnimationFrame(step);
  }

  private cancel(): void {
    if (this.started === null) return;
    this.reset();
  }

  private reset(): void {
    this.started = null;
    cancelAnimationFrame(this.raf);
    this.fill.style.width = "0";
    this.el.classList.remove("arming");
    setText(this.hint, this.idleHint);
  }
}
