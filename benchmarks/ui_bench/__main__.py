"""UI benchmark: ``python -m benchmarks.ui_bench [--vehicles 50 --rate 5 --duration 20]``.

A real GCS process, a fleet of agent-link clients sending telemetry at ``--rate`` Hz
each, and Debian's Chromium showing the live map (map and vehicle panel) as a viewer.
Measured in the page by the live store (gcs_web/src/live/store.ts):

- latency: a telemetry message's arrival in the browser → after the frame that shows it
  on the map and in the panel has been painted; target p95 < 50 ms;
- frame work: main-thread time of each frame that drew live updates (callbacks, style,
  layout, paint); target p95 < 16 ms (fits a 60 Hz frame).

Prints progress, a table, and one JSON line last.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

from playwright.sync_api import sync_playwright

from benchmarks.ui_bench.fleet import Craft, Fleet
from skydrop_contracts.geo import LocalProjection
from tests.support.gcs_client import HOME
from tests.ui.browser import CHROMIUM_ARGS, chromium_executable
from tests.ui.sync_gcs import PASSWORDS, running_gcs

LATENCY_TARGET_MS = 50.0
FRAME_TARGET_MS = 16.0

#: Frame intervals measured beside the app, for the record (vsync-bound: ~16.7 ms at best).
FRAME_PROBE = """() => {
  window.__frames = [];
  let last = performance.now();
  const tick = (t) => { window.__frames.push(t - last); last = t; requestAnimationFrame(tick); };
  requestAnimationFrame(tick);
}"""


def pct(values: list[float], p: float) -> float | None:
    if not values:
        return None
    s = sorted(values)
    return s[min(len(s), max(1, math.ceil(p / 100 * len(s)))) - 1]


def fmt(v: float | None) -> str:
    return "—" if v is None else f"{v:.1f}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m benchmarks.ui_bench", description=__doc__.split("\n\n")[0]
    )
    ap.add_argument("--vehicles", type=int, default=50)
    ap.add_argument("--rate", type=float, default=5.0, help="telemetry per vehicle per second")
    ap.add_argument("--duration", type=float, default=20.0, help="measured seconds")
    ap.add_argument("--warmup", type=float, default=5.0, help="seconds before measuring")
    args = ap.parse_args(argv)

    print(
        f"ui_bench: {args.vehicles} vehicles at {args.rate:g} Hz, {args.duration:g} s after {args.warmup:g} s warm-up",
        flush=True,
    )
    with running_gcs({"log_level": "warning"}) as gcs:
        admin = gcs.client("admin")
        centre = LocalProjection(HOME["lat"], HOME["lon"], HOME["alt_amsl"])
        crafts = []
        side = math.ceil(math.sqrt(args.vehicles))
        for i in range(args.vehicles):
            lat, lon = centre.reproject(
                (i // side - side / 2) * 120.0, (i % side - side / 2) * 120.0
            )
            home = {"lat": lat, "lon": lon, "alt_amsl": HOME["alt_amsl"]}
            _, token = gcs.run(gcs.api.create_vehicle(f"bench-{i + 1:03d}", home))
            crafts.append(Craft(token, lat, lon, HOME["alt_amsl"], 40.0 + (i % 5) * 5, i * 0.7))
        print(f"  registered {len(crafts)} vehicles on {gcs.url}", flush=True)
        assert admin.get("/api/vehicles").json()["total"] == args.vehicles

        fleet = Fleet(gcs.url, crafts, args.rate)
        fleet.start()
        try:
            with sync_playwright() as pw:
                browser = pw.chromium.launch(
                    executable_path=chromium_executable(), args=CHROMIUM_ARGS
                )
                page = browser.new_page(base_url=gcs.url, viewport={"width": 1600, "height": 1000})
                page.goto("/")
                page.get_by_label("Username").fill("viewer")
                page.get_by_label("Password").fill(PASSWORDS["viewer"])
                page.get_by_role("button", name="Log in").click()
                page.wait_for_function(
                    f"() => window.skydropDiagnostics && window.skydropDiagnostics().vehicles >= {args.vehicles}",
                    timeout=30_000,
                )
                page.wait_for_function(
                    f"() => document.querySelectorAll('.veh-icon').length >= {args.vehicles}",
                    timeout=30_000,
                )
                print("  all vehicles on the map; warming up", flush=True)
                time.sleep(args.warmup)
                page.evaluate(FRAME_PROBE)
                d0 = page.evaluate("() => window.skydropDiagnostics()")
                sent0 = fleet.sent[0]
                t_start = time.monotonic()
                while (elapsed := time.monotonic() - t_start) < args.duration:
                    time.sleep(min(2.0, args.duration - elapsed))
                    d = page.evaluate("() => window.skydropDiagnostics()")
                    shown = d["telemetryShown"] - d0["telemetryShown"]
                    recent = (
                        d["renderLatencyMs"][-min(shown, len(d["renderLatencyMs"])) :]
                        if shown
                        else []
                    )
                    print(
                        f"  {time.monotonic() - t_start:5.1f} s  shown {shown:6d}  latency p95 so far {fmt(pct(recent, 95))} ms",
                        flush=True,
                    )
                d1 = page.evaluate("() => window.skydropDiagnostics()")
                frames = page.evaluate("() => window.__frames")
                sent = fleet.sent[0] - sent0
                measured_s = time.monotonic() - t_start
                browser.close()
        finally:
            fleet.stop()

    shown = d1["telemetryShown"] - d0["telemetryShown"]
    drawn = d1["framesDrawn"] - d0["framesDrawn"]
    latency = d1["renderLatencyMs"][-shown:] if shown else []
    work = d1["frameWorkMs"][-drawn:] if drawn else []
    res = {
        "benchmark": "ui_bench",
        "vehicles": args.vehicles,
        "rate_hz": args.rate,
        "duration_s": round(measured_s, 1),
        "telemetry_sent": sent,
        "telemetry_shown": shown,
        "telemetry_dropped": d1["droppedTelemetry"] - d0["droppedTelemetry"],
        "latency_p50_ms": pct(latency, 50),
        "latency_p95_ms": pct(latency, 95),
        "latency_max_ms": max(latency) if latency else None,
        "frames_with_updates": drawn,
        "frame_work_p50_ms": pct(work, 50),
        "frame_work_p95_ms": pct(work, 95),
        "frame_interval_p95_ms": pct(frames, 95),
        # Other processes on the machine compete with Chromium: say how busy it was.
        "load_avg_1m": round(os.getloadavg()[0], 2),
        "cpus": os.cpu_count(),
        "latency_target_ms": LATENCY_TARGET_MS,
        "frame_target_ms": FRAME_TARGET_MS,
    }
    ok = (
        res["latency_p95_ms"] is not None
        and res["latency_p95_ms"] < LATENCY_TARGET_MS
        and res["frame_work_p95_ms"] is not None
        and res["frame_work_p95_ms"] < FRAME_TARGET_MS
    )
    res["pass"] = ok
    rows = [
        ("telemetry sent / shown", f"{sent} / {shown}", ""),
        (
            "messages per second shown",
            f"{shown / measured_s:.0f}",
            f"{args.vehicles * args.rate:.0f} offered",
        ),
        (
            "latency p50 / p95 / max (ms)",
            f"{fmt(res['latency_p50_ms'])} / {fmt(res['latency_p95_ms'])} / {fmt(res['latency_max_ms'])}",
            f"p95 < {LATENCY_TARGET_MS:g}",
        ),
        (
            "frame work p50 / p95 (ms)",
            f"{fmt(res['frame_work_p50_ms'])} / {fmt(res['frame_work_p95_ms'])}",
            f"p95 < {FRAME_TARGET_MS:g}",
        ),
        ("frames with updates", str(drawn), ""),
        (
            "frame interval p95 (ms)",
            fmt(res["frame_interval_p95_ms"]),
            "vsync-bound, for the record",
        ),
    ]
    w = max(len(r[0]) for r in rows)
    print()
    print(f"{'figure'.ljust(w)}  {'value':>26}  target")
    for name, value, target in rows:
        print(f"{name.ljust(w)}  {value:>26}  {target}")
    print(f"result: {'PASS' if ok else 'FAIL'}")
    print(json.dumps(res))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
