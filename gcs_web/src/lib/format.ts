/** Display formatting: one place for units, precision and the "no value" dash. */

export const DASH = "—";

function finite(v: number | null | undefined): v is number {
  return typeof v === "number" && Number.isFinite(v);
}

export function fmtNumber(v: number | null | undefined, digits = 1, unit = ""): string {
  if (!finite(v)) return DASH;
  const s = v.toFixed(digits);
  // "-0.0" reads as a sign error to an operator.
  const clean = Number(s) === 0 ? (0).toFixed(digits) : s;
  return unit ? `${clean} ${unit}` : clean;
}

/** Metres below 1 km, kilometres above. */
export function fmtDistance(m: number | null | undefined): string {
  if (!finite(m)) return DASH;
  if (Math.abs(m) < 1000) return `${Math.round(m)} m`;
  return `${(m / 1000).toFixed(2)} km`;
}

export function fmtAltitude(m: number | null | undefined): string {
  return fmtNumber(m, 1, "m");
}

export function fmtSpeed(mS: number | null | undefined): string {
  return fmtNumber(mS, 1, "m/s");
}

/** Heading in whole degrees 0..359 from radians (0 = north, clockwise). */
export function headingDeg(rad: number): number {
  const deg = Math.round((rad * 180) / Math.PI) % 360;
  return deg < 0 ? deg + 360 : deg;
}

export function fmtHeading(rad: number | null | undefined): string {
  if (!finite(rad)) return DASH;
  return `${String(headingDeg(rad)).padStart(3, "0")}°`;
}

/** Seconds as m:ss, or h:mm:ss from an hour. */
export function fmtDuration(s: number | null | undefined): string {
  if (!finite(s) || s < 0) return DASH;
  const total = Math.round(s);
  const h = Math.floor(total / 3600);
  const m = Math.floor((total % 3600) / 60);
  const sec = String(total % 60).padStart(2, "0");
  return h > 0 ? `${h}:${String(m).padStart(2, "0")}:${sec}` : `${m}:${sec}`;
}

export function fmtPercent(p: number | null | undefined): string {
  if (!finite(p)) return DASH;
  return `${Math.round(p)} %`;
}

export function fmtVolts(v: number | null | undefined): string {
  return fmtNumber(v, 1, "V");
}

export function fmtLatLon(lat: number | null | undefined, lon: number | null | undefined): string {
  if (!finite(lat) || !finite(lon)) return DASH;
  const ns = lat >= 0 ? "N" : "S";
  const ew = lon >= 0 ? "E" : "W";
  return `${Math.abs(lat).toFixed(6)}° ${ns}  ${Math.abs(lon).toFixed(6)}° ${ew}`;
}

/** Local time of an ISO timestamp, HH:MM:SS. */
export function fmtClock(iso: string | null | undefined): string {
  if (!iso) return DASH;
  const d = new Date(iso);
  if (Number.isNaN(d.getTime())) return DASH;
  return d.toLocaleTimeString([], { hour12: false });
}

export function fmtDateTime(iso: string | null | undefined): string {
  if (!iso) return DASH;
  const d = new Date(iso);
  if (Number.isNaN(d.getTime())) return DASH;
  return `${d.toLocaleDateString()} ${d.toLocaleTimeString([], { hour12: false })}`;
}

/** "in_flight" → "In flight": enum values as operators read them. */
export function humanize(value: string | null | undefined): string {
  if (!value) return DASH;
  const s = value.replace(/_/g, " ");
  return s.charAt(0).toUpperCase() + s.slice(1);
}
