/** Composition root of the browser UI: session check, login, then the app. */

import "./styles.css";
import { Api, ApiError } from "./api/client";
import { endpoints } from "./api/endpoints";
import type { UiConfig, User } from "./api/types";
import { App } from "./app";
import { LoginScreen } from "./screens/login";
import { setChildren } from "./ui/dom";

const root = document.getElementById("app") as HTMLElement;
const api = new Api();

async function boot(): Promise<void> {
  let user: User | null = null;
  try {
    user = await endpoints.me(api);
  } catch (e) {
    if (!(e instanceof ApiError) || e.status !== 401) {
      showLogin(e instanceof Error ? e.message : String(e));
      return;
    }
  }
  if (user) await enter(user);
  else showLogin(null);
}

function showLogin(message: string | null): void {
  const screen = new LoginScreen(api, message, (user) => void enter(user));
  setChildren(root, screen.el);
  screen.mounted();
}

async function enter(user: User): Promise<void> {
  let config: UiConfig;
  try {
    config = await endpoints.config(api);
  } catch (e) {
    showLogin(`the ground station's settings cannot be read: ${e instanceof Error ? e.message : String(e)}`);
    return;
  }
  const app = new App(root, api, config, user, () => {
    app.stop();
    api.onUnauthorized = null;
    showLogin(null);
  });
  api.onUnauthorized = () => {
    app.stop();
    api.onUnauthorized = null;
    showLogin("your session ended; log in again");
  };
  app.start();
}

void boot();
