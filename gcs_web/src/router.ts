/** Hash routes → screens. A hash router needs nothing from the server beyond index.html. */

import type { AppContext } from "./app";
import { DeliveryScreen } from "./screens/delivery";
import { DispatchScreen } from "./screens/dispatch";
import { FleetScreen } from "./screens/fleet";
import { HistoryScreen } from "./screens/history";
import { HistoryDetailScreen } from "./screens/historyDetail";
import { LiveScreen } from "./screens/live";
import { NewDeliveryScreen } from "./screens/newDelivery";
import { ParcelsScreen } from "./screens/parcels";

export interface Screen {
  el: HTMLElement;
  /** Called once the element is in the document (maps need their size). */
  mounted?(): void;
  destroy(): void;
}

type Factory = (ctx: AppContext, params: Record<string, string>) => Screen;

export const NAV = [
  { hash: "#/live", label: "Live map", actOnly: false },
  { hash: "#/fleet", label: "Fleet", actOnly: false },
  { hash: "#/parcels", label: "Parcels", actOnly: false },
  { hash: "#/dispatch", label: "Dispatch", actOnly: false },
  { hash: "#/deliveries/new", label: "New delivery", actOnly: true },
  { hash: "#/history", label: "History", actOnly: false },
];

const ROUTES: { pattern: RegExp; nav: string; create: Factory }[] = [
  {
    pattern: /^#\/live(?:\?vehicle=(?<vehicle>\d+))?$/,
    nav: "#/live",
    create: (ctx, p) => new LiveScreen(ctx, p.vehicle ? Number(p.vehicle) : null),
  },
  { pattern: /^#\/fleet$/, nav: "#/fleet", create: (ctx) => new FleetScreen(ctx) },
  { pattern: /^#\/parcels$/, nav: "#/parcels", create: (ctx) => new ParcelsScreen(ctx) },
  { pattern: /^#\/dispatch$/, nav: "#/dispatch", create: (ctx) => new DispatchScreen(ctx) },
  {
    pattern: /^#\/deliveries\/new(?:\?parcel=(?<parcel>\d+))?$/,
    nav: "#/deliveries/new",
    create: (ctx, p) => new NewDeliveryScreen(ctx, p.parcel ? Number(p.parcel) : null),
  },
  { pattern: /^#\/deliveries\/(?<id>\d+)$/, nav: "#/live", create: (ctx, p) => new DeliveryScreen(ctx, Number(p.id)) },
  { pattern: /^#\/history$/, nav: "#/history", create: (ctx) => new HistoryScreen(ctx) },
  {
    pattern: /^#\/history\/(?<id>\d+)$/,
    nav: "#/history",
    create: (ctx, p) => new HistoryDetailScreen(ctx, Number(p.id)),
  },
];

export function matchRoute(hash: string): { nav: string; params: Record<string, string>; create: Factory } | null {
  for (const r of ROUTES) {
    const m = r.pattern.exec(hash);
    if (m) {
      const params: Record<string, string> = {};
      for (const [k, v] of Object.entries(m.groups ?? {})) if (v !== undefined) params[k] = v;
      return { nav: r.nav, params, create: r.create };
    }
  }
  return null;
}
