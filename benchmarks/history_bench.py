"""Delivery history at scale on PostgreSQL: 10 000 deliveries, 1 000 000 track points.

Creates its own database (random name) on the server at SKYDROP_BENCH_POSTGRES_URL
(default: SKYDROP_TEST_POSTGRES_URL, then postgresql://postgres@127.0.0.1:5432/postgres),
migrates it, bulk-loads it with COPY, then times through the real app (in-process
ASGI, bearer auth, JSON serialisation included):

- a filtered, paginated delivery list (status + vehicle + date range, page 3 of 50);
- one delivery's detail with its full track (100 points), events and commands;
- the same track as CSV.

Target: each under 100 ms at the median. Prints a table; the last line is JSON.

    python -m benchmarks.history_bench [--deliveries 10000] [--points-per-delivery 100] [--runs 60]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import math
import os
import random
import statistics
import sys
import time
import uuid
from collections.abc import Awaitable, Callable, Iterator
from contextlib import contextmanager
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import Any

import httpx
import psycopg
from psycopg import sql
from sqlalchemy.engine import make_url

from gcs_server import migrate
from gcs_server.config import Settings
from gcs_server.logs import configure_logging
from gcs_server.main import create_app
from gcs_server.schemas.users import UserCreate
from gcs_server.security import PasswordHasher
from gcs_server.services import users
from gcs_server.services.audit import SYSTEM

TARGET_MS = 100.0
VEHICLES = 20
EVENTS_PER_DELIVERY = 8
PASSWORD = "benchmark password"
HOME = (36.38310, 127.36630, 72.0)
#: Finished deliveries dominate a real history; the rest are spread over the other states.
STATUSES = (
    ["completed"] * 80 + ["returned"] * 8 + ["failed"] * 5 + ["aborted"] * 4 + ["cancelled"] * 3
)


def log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def admin_url() -> str:
    return os.environ.get(
        "SKYDROP_BENCH_POSTGRES_URL",
        os.environ.get(
            "SKYDROP_TEST_POSTGRES_URL", "postgresql://postgres@127.0.0.1:5432/postgres"
        ),
    )


@contextmanager
def scratch_database() -> Iterator[str]:
    name = f"skydrop_bench_{uuid.uuid4().hex[:10]}"
    with psycopg.connect(admin_url(), autocommit=True) as conn:
        conn.execute(sql.SQL("CREATE DATABASE {}").format(sql.Identifier(name)))
    try:
        yield make_url(admin_url()).set(database=name).render_as_string(hide_password=False)
    finally:
        with psycopg.connect(admin_url(), autocommit=True) as conn:
            conn.execute(
                sql.SQL("DROP DATABASE IF EXISTS {} WITH (FORCE)").format(sql.Identifier(name))
            )


def _plain(url: str) -> str:
    return make_url(url).set(drivername="postgresql").render_as_string(hide_password=False)


def _copy(
    conn: psycopg.Connection[Any],
    table: str,
    columns: str,
    rows: Iterator[tuple[Any, ...]],
    total: int,
) -> None:
    started = time.perf_counter()
    with conn.cursor() as cur, cur.copy(f"COPY {table} ({columns}) FROM STDIN") as copy:
        for count, row in enumerate(rows, start=1):
            copy.write_row(row)
            if count % 200_000 == 0:
                log(f"  {table}: {count:>9,} / {total:,}")
    log(f"  {table}: {total:,} rows in {time.perf_counter() - started:.1f} s")


def load(url: str, deliveries: int, points_per_delivery: int, seed: int) -> None:
    rng = random.Random(seed)
    now = datetime.now(UTC)
    year_ago = now - timedelta(days=365)
    lat0, lon0, alt0 = HOME
    with psycopg.connect(_plain(url)) as conn:
        user_id = conn.execute("SELECT id FROM users LIMIT 1").fetchone()[0]  # type: ignore[index]
        _copy(conn, "vehicles",
              "id, name, description, token_hash, home_lat, home_lon, home_alt_amsl, status, disabled, flight_time_s, "
              "cruise_speed_m_s, climb_speed_m_s, descent_speed_m_s, max_payload_kg, battery_reserve_pct, created_at, updated_at, "
              "ops_status, ops_reason, ops_changed_at",
              ((v, f"hexa-{v:02d}", "", "0" * 64, lat0, lon0, alt0, "offline", False, 1260.0, 10.0, 2.5, 1.5, 5.0, 20.0, year_ago, year_ago,
                "available", "", year_ago)
               for v in range(1, VEHICLES + 1)), VEHICLES)  # fmt: skip
        created = sorted(
            year_ago + timedelta(seconds=rng.uniform(0, 365 * 86400)) for _ in range(deliveries)
        )
        statuses = [rng.choice(STATUSES) for _ in range(deliveries)]
        parcel_status = {
            "completed": "delivered",
            "returned": "returned",
            "failed": "failed",
            "aborted": "returned",
            "cancelled": "cancelled",
        }
        _copy(conn, "parcels",
              "id, tracking_code, description, weight_kg, sender_name, sender_phone, recipient_name, recipient_phone, "
              "recipient_address, status, created_by_id, created_at, updated_at, status_changed_at, priority",
              ((i, f"SD-BENCH{i:06d}", "", round(rng.uniform(0.2, 5.0), 2), "", "", f"Recipient {i}", "+82 10 0000 0000",
                f"Roof {i % 50}", parcel_status[statuses[i - 1]], user_id, created[i - 1], created[i - 1], created[i - 1], 0)
               for i in range(1, deliveries + 1)), deliveries)  # fmt: skip
        landing = json.dumps(
            {
                "use_vision": True,
                "marker_size_m": 1.5,
                "on_marker_not_found": "position_land",
                "drop_tolerance_m": 0.5,
            }
        )
        _copy(conn, "deliveries",
              "id, parcel_id, vehicle_id, status, landing_settings, route_length_m, estimated_flight_time_s, created_by_id, "
              "started_by_id, created_at, updated_at, started_at, ended_at, result, fence_revision",
              ((i, i, (i % VEHICLES) + 1, statuses[i - 1], landing, 1200.0, 600.0, user_id, user_id, created[i - 1],
                created[i - 1], created[i - 1] + timedelta(minutes=2), created[i - 1] + timedelta(minutes=14), "", 0)
               for i in range(1, deliveries + 1)), deliveries)  # fmt: skip
        _copy(conn, "delivery_points", "delivery_id, seq, lat, lon, alt_amsl",
              ((i, seq, lat0 + 0.005 * seq, lon0 + 0.005 * seq, alt0 + (30.0 if seq == 1 else 12.0 * seq / 2))
               for i in range(1, deliveries + 1) for seq in range(3)), deliveries * 3)  # fmt: skip
        _copy(conn, "commands", "command_id, delivery_id, vehicle_id, action, status, issued_by_id, issued_at, answered_at, result_message",
              ((uuid.UUID(int=rng.getrandbits(128)), i, (i % VEHICLES) + 1, "start", "succeeded", user_id,
                created[i - 1] + timedelta(minutes=2), created[i - 1] + timedelta(minutes=2, seconds=1), "")
               for i in range(1, deliveries + 1)), deliveries)  # fmt: skip
        _copy(conn, "delivery_events", "event_id, vehicle_id, delivery_id, seq, kind, agent_state, message, body, ts, received_at",
              ((uuid.UUID(int=rng.getrandbits(128)).hex, (i % VEHICLES) + 1, i, e, "state_changed", "enroute", "", "{}",
                created[i - 1] + timedelta(seconds=90 * e), created[i - 1] + timedelta(seconds=90 * e))
               for i in range(1, deliveries + 1) for e in range(EVENTS_PER_DELIVERY)), deliveries * EVENTS_PER_DELIVERY)  # fmt: skip

        def track() -> Iterator[tuple[Any, ...]]:
            for i in range(1, deliveries + 1):
                start = created[i - 1] + timedelta(minutes=2)
                vehicle = (i % VEHICLES) + 1
                for k in range(points_per_delivery):
                    f = k / points_per_delivery
                    yield (i, vehicle, start + timedelta(seconds=k), lat0 + 0.01 * f, lon0 + 0.01 * f, alt0 + 30.0,
                           30.0, 10.0, 0.7, 100.0 - 40.0 * f, 50.0 - 4.0 * f, "MISSION", "enroute")  # fmt: skip

        _copy(conn, "track_points",
              "delivery_id, vehicle_id, ts, lat, lon, alt_amsl, alt_rel, speed_m_s, heading_rad, battery_pct, battery_v, "
              "flight_mode, agent_state",
              track(), deliveries * points_per_delivery)  # fmt: skip
        for table in ("vehicles", "parcels", "deliveries", "commands"):
            conn.execute(
                f"SELECT setval(pg_get_serial_sequence('{table}', 'id'), (SELECT max(id) FROM {table}))"
            )
        conn.commit()
        conn.autocommit = True
        conn.execute("VACUUM ANALYZE")


async def _create_user(settings: Settings) -> None:
    from gcs_server.db import create_engine_for, session_factory

    engine = create_engine_for(settings.database_url)
    try:
        async with session_factory(engine)() as session:
            await users.create_user(
                session,
                PasswordHasher(settings),
                SYSTEM,
                UserCreate(username="bench", password=PASSWORD, role="viewer"),
            )
    finally:
        await engine.dispose()


async def _time(call: Callable[[], Awaitable[httpx.Response]], runs: int) -> list[float]:
    for _ in range(5):  # warm caches and the connection pool
        (await call()).raise_for_status()
    samples = []
    for _ in range(runs):
        started = time.perf_counter()
        response = await call()
        samples.append((time.perf_counter() - started) * 1000)
        response.raise_for_status()
    return samples


async def measure(
    settings: Settings, deliveries: int, runs: int, seed: int
) -> dict[str, dict[str, float]]:
    rng = random.Random(seed + 1)
    app = create_app(settings)
    async with app.router.lifespan_context(app):
        transport = httpx.ASGITransport(app=app)
        async with httpx.AsyncClient(transport=transport, base_url="http://bench") as client:
            token = (
                await client.post(
                    "/api/auth/login", json={"username": "bench", "password": PASSWORD}
                )
            ).json()["access_token"]
            client.headers["Authorization"] = f"Bearer {token}"
            now = datetime.now(UTC)
            window = {
                "created_from": (now - timedelta(days=240)).isoformat(),
                "created_to": (now - timedelta(days=60)).isoformat(),
            }
            listing = await client.get(
                "/api/deliveries",
                params={
                    "status": "completed",
                    "vehicle_id": 7,
                    **window,
                    "limit": 50,
                    "offset": 100,
                },
            )
            listing.raise_for_status()
            log(
                f"  list: {listing.json()['total']} matching, page of {len(listing.json()['items'])}"
            )
            target = rng.randint(1, deliveries)
            detail = await client.get(f"/api/deliveries/{target}")
            log(
                f"  detail of delivery {target}: {len(detail.json()['track'])} track points, {len(detail.json()['events'])} events"
            )

            async def list_page() -> httpx.Response:
                params: dict[str, str | int] = {
                    "status": "completed",
                    "vehicle_id": rng.randint(1, VEHICLES),
                    **window,
                    "limit": 50,
                    "offset": 100,
                }
                return await client.get("/api/deliveries", params=params)

            async def full_track() -> httpx.Response:
                return await client.get(f"/api/deliveries/{rng.randint(1, deliveries)}")

            async def track_csv() -> httpx.Response:
                return await client.get(f"/api/deliveries/{rng.randint(1, deliveries)}/track.csv")

            results = {}
            for name, call in (
                ("delivery_list_filtered_page", list_page),
                ("delivery_detail_full_track", full_track),
                ("track_csv", track_csv),
            ):
                samples = await _time(call, runs)
                results[name] = {
                    "median_ms": round(statistics.median(samples), 2),
                    "p95_ms": round(sorted(samples)[max(0, math.ceil(0.95 * len(samples)) - 1)], 2),
                    "min_ms": round(min(samples), 2),
                }
                log(f"  {name}: median {results[name]['median_ms']} ms")
            return results


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--deliveries", type=int, default=10_000)
    parser.add_argument("--points-per-delivery", type=int, default=100)
    parser.add_argument("--runs", type=int, default=60)
    parser.add_argument("--seed", type=int, default=7)
    args = parser.parse_args()
    configure_logging("warning", json_lines=False)  # no access log line per timed request
    log(
        f"history_bench: {args.deliveries:,} deliveries, {args.deliveries * args.points_per_delivery:,} track points on PostgreSQL"
    )
    with scratch_database() as url:
        settings = Settings(
            _env_file=None,
            database_url=url,
            web_dir=Path("/nonexistent"),
            argon2_memory_kib=1024,
            argon2_time_cost=1,
        )
        started = time.perf_counter()
        migrate.upgrade(url)
        asyncio.run(_create_user(settings))
        log("loading (COPY) ...")
        load(url, args.deliveries, args.points_per_delivery, args.seed)
        load_s = time.perf_counter() - started
        log(f"loaded in {load_s:.1f} s; timing {args.runs} runs per query ...")
        results = asyncio.run(measure(settings, args.deliveries, args.runs, args.seed))
    print()
    print(
        f"{'query':<32} {'median ms':>10} {'p95 ms':>9} {'min ms':>9}  target < {TARGET_MS:.0f} ms"
    )
    for name, figures in results.items():
        verdict = "ok" if figures["median_ms"] < TARGET_MS else "SLOW"
        print(
            f"{name:<32} {figures['median_ms']:>10.2f} {figures['p95_ms']:>9.2f} {figures['min_ms']:>9.2f}  {verdict}"
        )
    summary = {
        "benchmark": "history_bench",
        "deliveries": args.deliveries,
        "track_points": args.deliveries * args.points_per_delivery,
        "load_s": round(load_s, 1),
        "runs": args.runs,
        "target_median_ms": TARGET_MS,
        **{
            f"{name}_{key}": value
            for name, figures in results.items()
            for key, value in figures.items()
        },
        "ok": all(figures["median_ms"] < TARGET_MS for figures in results.values()),
    }
    print(json.dumps(summary))
    return 0 if summary["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
