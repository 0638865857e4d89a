/** Login: username and password; the role of the account decides what the UI enables. */

import { type Api, ApiError } from "../api/client";
import { endpoints } from "../api/endpoints";
import type { User } from "../api/types";
import { h } from "../ui/dom";
import { FormFields, input } from "../ui/form";

export class LoginScreen {
  readonly el: HTMLElement;
  private readonly fields = new FormFields();

  constructor(
    private readonly api: Api,
    message: string | null,
    private readonly onLogin: (user: User) => void,
  ) {
    const submit = h("button", { type: "submit", class: "btn primary" }, "Log in");
    const form = h(
      "form",
      { "aria-label": "Log in" },
      this.fields.errors,
      this.fields.field("username", "Username", input("text", { autocomplete: "username", required: true })),
      this.fields.field(
        "password",
        "Password",
        input("password", { autocomplete: "current-password", required: true }),
      ),
      submit,
    );
    form.addEventListener("submit", async (e) => {
      e.preventDefault();
      submit.disabled = true;
      try {
        const out = await endpoints.login(
          this.api,
          this.fields.value("username"),
          this.fields.control("password").value,
        );
        this.onLogin(out.user);
      } catch (err) {
        if (err instanceof ApiError) this.fields.show(err.errors);
        else this.fields.show({ fields: {}, form: [String(err)] });
      } finally {
        submit.disabled = false;
      }
    });
    this.el = h(
      "div",
      { class: "login card" },
      h("h1", {}, "Skydrop ground station"),
      message ? h("p", { class: "warning", role: "status" }, message) : null,
      form,
    );
  }

  mounted(): void {
    this.fields.control("username").focus();
  }
}
