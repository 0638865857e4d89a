/**
 * The REST client: same-origin fetch with the session cookie the GCS sets at login,
 * errors turned into ApiError with per-field messages (lib/apiErrors).
 */

import { type FieldErrors, parseErrorBody } from "../lib/apiErrors";

export class ApiError extends Error {
  constructor(
    readonly status: number,
    readonly errors: FieldErrors,
    /** The error's JSON body as sent, for answers with more than messages (route violations). */
    readonly body: unknown = null,
  ) {
    super(errors.form[0] ?? Object.values(errors.fields)[0]?.[0] ?? `HTTP ${status}`);
  }
}

export type Query = Record<string, string | number | boolean | null | undefined>;

export function withQuery(path: string, query: Query = {}): string {
  const params = new URLSearchParams();
  for (const [k, v] of Object.entries(query)) {
    if (v !== null && v !== undefined && v !== "") params.set(k, String(v));
  }
  const qs = params.toString();
  return qs ? `${path}?${qs}` : path;
}

export class Api {
  /** Called on any 401 so the app can return to the login screen. */
  onUnauthorized: (() => void) | null = null;

  async request<T>(method: string, path: string, body?: unknown): Promise<T> {
    const init: RequestInit = { method, credentials: "same-origin", headers: { Accept: "application/json" } };
    if (body !== undefined) {
      init.body = JSON.stringify(body);
      (init.headers as Record<string, string>)["Content-Type"] = "application/json";
    }
    let res: Response;
    try {
      res = await fetch(path, init);
    } catch {
      throw new ApiError(0, { fields: {}, form: ["the ground station cannot be reached"] });
    }
    if (res.status === 204) return undefined as T;
    const text = await res.text();
    let data: unknown = null;
    if (text) {
      try {
        data = JSON.parse(text);
      } catch {
        data = null;
      }
    }
    if (!res.ok) {
      if (res.status === 401 && !path.endsWith("/auth/login")) this.onUnauthorized?.();
      throw new ApiError(res.status, parseErrorBody(res.status, data), data);
    }
    return data as T;
  }

  get<T>(path: string, query?: Query): Promise<T> {
    return this.request<T>("GET", withQuery(path, query));
  }

  post<T>(path: string, body?: unknown): Promise<T> {
    return this.request<T>("POST", path, body ?? {});
  }
}
