/**
 * Turning the API's error bodies into what the operator reads: FastAPI/pydantic 422
 * details become one message per form field, anything else one message for the form.
 */

export interface FieldErrors {
  /** Field name (dotted for nested fields, e.g. "points.2.alt_amsl") → messages. */
  fields: Record<string, string[]>;
  /** Errors not tied to a field. */
  form: string[];
}

interface ErrorItem {
  loc?: unknown;
  msg?: unknown;
  message?: unknown;
  /** Route rule errors name the delivery point at fault (0-based). */
  index?: unknown;
}

/** Request parts FastAPI puts in front of the field path. */
const LOC_ROOTS = new Set(["body", "query", "path"]);

function cleanMessage(msg: string): string {
  // pydantic prefixes custom validator messages with "Value error, ".
  return msg.replace(/^Value error, /, "");
}

function itemPath(item: ErrorItem): string[] {
  if (Array.isArray(item.loc)) {
    const loc = item.loc.map(String);
    return LOC_ROOTS.has(loc[0] ?? "") ? loc.slice(1) : loc;
  }
  if (typeof item.index === "number") return ["points", String(item.index)];
  return [];
}

function addFieldError(out: FieldErrors, field: string, msg: string): void {
  const messages = out.fields[field];
  if (messages) messages.push(msg);
  else out.fields[field] = [msg];
}

/**
 * Accepts FastAPI's default `{detail: [...]}` and the GCS's `{detail: "...", errors: [...]}`
 * and `{detail: "...", point_index: n}`.
 */
export function parseErrorBody(status: number, body: unknown): FieldErrors {
  const out: FieldErrors = { fields: {}, form: [] };
  const b = (body ?? {}) as { detail?: unknown; errors?: unknown; point_index?: unknown };
  const items = Array.isArray(b.detail) ? b.detail : Array.isArray(b.errors) ? b.errors : [];
  for (const item of items as ErrorItem[]) {
    const raw = typeof item.msg === "string" ? item.msg : typeof item.message === "string" ? item.message : "";
    const msg = raw ? cleanMessage(raw) : "invalid value";
    const path = itemPath(item);
    if (path.length === 0) out.form.push(msg);
    else addFieldError(out, path.join("."), msg);
  }
  if (typeof b.detail === "string" && typeof b.point_index === "number") {
    // A route rule broken at one delivery point (gcs_server RouteError).
    addFieldError(out, `points.${b.point_index}`, b.detail);
  } else if (typeof b.detail === "string" && Object.keys(out.fields).length === 0 && out.form.length === 0) {
    out.form.push(b.detail);
  }
  if (out.form.length === 0 && Object.keys(out.fields).length === 0) {
    out.form.push(status >= 500 ? `server error (${status})` : `request refused (${status})`);
  }
  return out;
}
