// @vitest-environment happy-dom
import { describe, expect, it } from "vitest";
import { confirmDialog } from "../src/ui/dialog";
import { HoldButton } from "../src/ui/holdButton";

const sleep = (ms: number) => new Promise((r) => setTimeout(r, ms));

function holdButton(holdMs = 60) {
  let fired = 0;
  const b = new HoldButton({
    label: "Abort",
    className: "abort",
    holdMs,
    shortcut: "x",
    onConfirm: () => (fired += 1),
  });
  document.body.append(b.el);
  return { b, fired: () => fired };
}

const pointer = (type: string) => new PointerEvent(type, { button: 0, pointerId: 1, bubbles: true });

describe("hold-to-confirm", () => {
  it("a click does nothing", async () => {
    const { b, fired } = holdButton();
    b.el.click();
    b.el.dispatchEvent(pointer("pointerdown"));
    b.el.dispatchEvent(pointer("pointerup"));
    await sleep(120);
    expect(fired()).toBe(0);
  });

  it("holding for the full time confirms once", async () => {
    const { b, fired } = holdButton();
    b.el.dispatchEvent(pointer("pointerdown"));
    await sleep(150);
    b.el.dispatchEvent(pointer("pointerup"));
    expect(fired()).toBe(1);
  });

  it("letting go early cancels", async () => {
    const { b, fired } = holdButton(200);
    b.el.dispatchEvent(pointer("pointerdown"));
    await sleep(50);
    b.el.dispatchEvent(pointer("pointerup"));
    await sleep(250);
    expect(fired()).toBe(0);
  });

  it("a disabled button never confirms and says why", async () => {
    const { b, fired } = holdButton();
    b.setEnabled(false, "the vehicle is not airborne");
    b.el.dispatchEvent(pointer("pointerdown"));
    await sleep(150);
    expect(fired()).toBe(0);
    expect(b.el.title).toBe("the vehicle is not airborne");
  });

  it("Space held on the focused button confirms; a tap does not", async () => {
    const { b, fired } = holdButton();
    b.el.dispatchEvent(new KeyboardEvent("keydown", { key: " ", bubbles: true }));
    b.el.dispatchEvent(new KeyboardEvent("keyup", { key: " ", bubbles: true }));
    await sleep(120);
    expect(fired()).toBe(0);
    b.el.dispatchEvent(new KeyboardEvent("keydown", { key: " ", bubbles: true }));
    await sleep(150);
    expect(fired()).toBe(1);
  });
});

describe("confirmation dialog", () => {
  it("starts on Cancel, so Enter or Escape never confirms", async () => {
    const answer = confirmDialog({
      title: "Abort?",
      message: "m",
      confirmLabel: "Confirm Abort",
      tone: "abort",
      key: "x",
    });
    const cancel = [...document.querySelectorAll("button")].find((b) => b.textContent === "Cancel");
    expect(document.activeElement).toBe(cancel);
    document.dispatchEvent(new KeyboardEvent("keydown", { key: "Escape", bubbles: true }));
    expect(await answer).toBe(false);
    expect(document.querySelector('[role="alertdialog"]')).toBeNull();
  });

  it("the shortcut key pressed again confirms", async () => {
    const answer = confirmDialog({
      title: "Hold?",
      message: "m",
      confirmLabel: "Confirm Hold",
      tone: "hold",
      key: "h",
    });
    document.dispatchEvent(new KeyboardEvent("keydown", { key: "h", bubbles: true }));
    expect(await answer).toBe(true);
  });
});
