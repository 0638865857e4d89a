/**
 * A modal confirmation. Focus starts on Cancel so Enter or Escape never confirms; the
 * operator confirms with the button or by pressing the command's key a second time.
 */

import { h } from "./dom";

export interface ConfirmOptions {
  title: string;
  message: string;
  confirmLabel: string;
  tone: string;
  /** Pressing this key in the dialog confirms (the shortcut that opened it). */
  key?: string;
}

export function confirmDialog(opts: ConfirmOptions): Promise<boolean> {
  return new Promise((resolve) => {
    const previous = document.activeElement as HTMLElement | null;
    const titleId = `dlg-${Math.random().toString(36).slice(2, 8)}`;
    const close = (ok: boolean) => {
      document.removeEventListener("keydown", onKey, true);
      backdrop.remove();
      previous?.focus?.();
      resolve(ok);
    };
    const onKey = (e: KeyboardEvent) => {
      if (e.key === "Escape") {
        e.preventDefault();
        close(false);
      } else if (opts.key && e.key.toLowerCase() === opts.key && !e.repeat) {
        e.preventDefault();
        close(true);
      }
      e.stopPropagation();
    };
    const cancel = h("button", { type: "button", class: "btn", onclick: () => close(false) }, "Cancel");
    const confirm = h(
      "button",
      { type: "button", class: `btn ${opts.tone === "abort" ? "danger" : "primary"}`, onclick: () => close(true) },
      opts.confirmLabel,
    );
    const dialog = h(
      "div",
      { class: "dialog", role: "alertdialog", "aria-modal": "true", "aria-labelledby": titleId },
      h("h3", { id: titleId }, opts.title),
      h("p", {}, opts.message),
      opts.key
        ? h("p", { class: "muted" }, `Press ${opts.key.toUpperCase()} again or the button to confirm; Escape cancels.`)
        : null,
      h("div", { class: "row" }, h("span", { class: "grow" }), cancel, confirm),
    );
    const backdrop = h("div", { class: "dialog-backdrop" }, dialog);
    document.body.append(backdrop);
    document.addEventListener("keydown", onKey, true);
    cancel.focus();
  });
}
