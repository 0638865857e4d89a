/**
 * Pre-flight estimate of a delivery, the same model the GCS checks on save
 * (gcs_server/flightplan/validation.py): the outbound mission M and the return R over
 * the same points reversed, each leg's climb or descent timed apart from its horizontal
 * part, plus a fixed allowance per landing; all on one battery, less the reserve.
 */

import { distanceM } from "./geo";
import type { Route } from "./route";

export interface FlightEnvelope {
  flightTimeS: number;
  cruiseSpeedMS: number;
  climbSpeedMS: number;
  descentSpeedMS: number;
  batteryReservePct: number;
  maxPayloadKg: number;
  /** Time budgeted for each landing (marker search and slow descent), s. */
  landingAllowanceS: number;
}

export interface Estimate {
  /** One way, horizontal, dp_1 → dp_n, m. */
  lengthM: number;
  outboundS: number;
  returnS: number;
  /** Out and back with both landings, s. */
  roundTripS: number;
  /** Flight time after the reserve, s. */
  usableS: number;
  /** Share of a full battery the round trip uses, %. */
  batteryUsedPct: number;
  /** Expected battery on landing home from the current level; null when unknown. */
  batteryAtEndPct: number | null;
  /** What makes the plan unflyable; the GCS refuses to save these. */
  problems: string[];
  warnings: string[];
}

function legTimeS(a: Route[number], b: Route[number], env: FlightEnvelope): number {
  const climb = b.alt_amsl - a.alt_amsl;
  const vertical = climb > 0 ? env.climbSpeedMS : env.descentSpeedMS;
  return distanceM(a, b) / env.cruiseSpeedMS + Math.abs(climb) / vertical;
}

export function estimateDelivery(
  route: Route,
  env: FlightEnvelope,
  batteryPct: number | null,
  payloadKg: number | null,
): Estimate {
  let lengthM = 0;
  let outboundS = 0;
  let returnS = 0;
  for (let i = 0; i + 1 < route.length; i++) {
    lengthM += distanceM(route[i], route[i + 1]);
    outboundS += legTimeS(route[i], route[i + 1], env);
    returnS += legTimeS(route[i + 1], route[i], env);
  }
  const problems: string[] = [];
  const warnings: string[] = [];
  if (route.length >= 2) {
    outboundS += env.landingAllowanceS;
    returnS += env.landingAllowanceS;
  }
  const roundTripS = outboundS + returnS;
  const usableS = env.flightTimeS * (1 - env.batteryReservePct / 100);
  const batteryUsedPct = (100 * roundTripS) / env.flightTimeS;
  const batteryAtEndPct = batteryPct === null ? null : batteryPct - batteryUsedPct;

  if (route.length >= 2 && roundTripS > usableS) {
    problems.push(
      `the round trip needs about ${(roundTripS / 60).toFixed(1)} min but the vehicle has ` +
        `${(usableS / 60).toFixed(1)} min after its ${env.batteryReservePct} % reserve`,
    );
  }
  if (payloadKg !== null && payloadKg > env.maxPayloadKg) {
    problems.push(`the parcel weighs ${payloadKg} kg; the vehicle carries at most ${env.maxPayloadKg} kg`);
  }
  if (batteryAtEndPct !== null && route.length >= 2 && batteryAtEndPct < env.batteryReservePct) {
    warnings.push(
      `with the battery at ${Math.round(batteryPct ?? 0)} % now it would land home with about ` +
        `${Math.round(batteryAtEndPct)} %, below the ${env.batteryReservePct} % reserve: charge or swap first`,
    );
  }
  return { lengthM, outboundS, returnS, roundTripS, usableS, batteryUsedPct, batteryAtEndPct, problems, warnings };
}
