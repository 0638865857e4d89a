// @vitest-environment happy-dom
import { afterEach, describe, expect, it } from "vitest";
import type { Api } from "../src/api/client";
import type { UiConfig } from "../src/api/types";
import type { AppContext } from "../src/app";
import type { ZoneOut } from "../src/generated/contracts";
import { LiveStore } from "../src/live/store";
import { LiveScreen } from "../src/screens/live";

const HOME = { lat: 36.3831, lon: 127.3663, alt_amsl: 72 };

function zone(id: number, kind: ZoneOut["kind"], fields: Partial<ZoneOut> = {}): ZoneOut {
  const d = 0.0002 * id;
  return {
    id,
    name: `zone ${id}`,
    reason: "",
    kind,
    geometry: {
      type: "polygon",
      vertices: [
        { lat: HOME.lat - d, lon: HOME.lon - d },
        { lat: HOME.lat - d, lon: HOME.lon + d },
        { lat: HOME.lat + d, lon: HOME.lon + d },
      ],
    },
    floor_amsl_m: 0,
    ceiling_amsl_m: 300,
    active_from: null,
    active_until: null,
    created_at: "2026-01-01T00:00:00Z",
    updated_at: "2026-01-01T00:00:00Z",
    ...fields,
  };
}

/** The screen's context with an API that answers the zone list and nothing else of note. */
function context(zones: ZoneOut[]): AppContext {
  const api = {
    get: async (path: string) => (path === "/api/zones" ? { items: zones, total: zones.length } : { items: [] }),
  } as unknown as Api;
  const vehicles = {
    all: () => [],
    get: () => undefined,
    name: (id: number) => `vehicle ${id}`,
    onChange: () => () => {},
  };
  return {
    api,
    config: { map_tile_url: "" } as unknown as UiConfig,
    user: { username: "viewer", role: "viewer" },
    canAct: false,
    store: new LiveStore({ staleMs: 3000, trailLength: 3 }),
    vehicles,
    navigate: () => {},
  } as unknown as AppContext;
}

const settle = () => new Promise((r) => setTimeout(r, 0));

describe("the live map's airspace", () => {
  let screen: LiveScreen | null = null;
  afterEach(() => {
    screen?.destroy();
    screen?.el.remove();
    screen = null;
  });

  it("draws the zones in force and the obstacles, in the overlay pane under the markers", async () => {
    const later = new Date(Date.now() + 3_600_000).toISOString();
    const over = new Date(Date.now() - 3_600_000).toISOString();
    screen = new LiveScreen(
      context([
        zone(1, "keep_out"),
        zone(2, "keep_in"),
        zone(3, "obstacle"),
        zone(4, "keep_out", { active_from: later }),
        zone(5, "keep_out", { active_until: over }),
      ]),
    );
    document.body.append(screen.el);
    screen.mounted();
    await settle();
    const drawn = [...screen.el.querySelectorAll(".leaflet-overlay-pane path[data-zone]")];
    expect(drawn.map((p) => [p.getAttribute("data-zone"), p.getAttribute("class")?.match(/zone-\w+/)?.[0]])).toEqual([
      ["2", "zone-keep_in"], // first: under the zones inside it
      ["1", "zone-keep_out"],
      ["3", "zone-obstacle"],
    ]);
  });
});
