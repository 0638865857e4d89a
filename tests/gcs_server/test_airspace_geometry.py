"""The route check and the planner on in-memory zones: time windows, keep-in areas, projection."""

from __future__ import annotations

from datetime import UTC, datetime, timedelta
from typing import Any

import numpy as np
import pytest

from gcs_server.airspace.check import Airspace, Buffers, schedule
from gcs_server.airspace.planner import PlanError, plan_route
from gcs_server.models import Zone, ZoneKind
from skydrop_contracts.geo import GeoPoint, LocalProjection, distance_m

START = GeoPoint(lat=36.38310, lon=127.36630, alt_amsl=72.0)
END = GeoPoint(lat=36.38490, lon=127.36630, alt_amsl=72.0)  # 200 m north
MID = GeoPoint(lat=36.38400, lon=127.36630, alt_amsl=100.0)
T0 = datetime(2030, 1, 1, tzinfo=UTC)
BUFFERS = Buffers(horizontal_m=10.0, vertical_m=5.0)


def zone(kind: ZoneKind, geometry: dict[str, Any], **fields: Any) -> Zone:
    values: dict[str, Any] = {"id": 1, "floor_amsl_m": 0.0, "ceiling_amsl_m": 300.0, **fields}
    return Zone(name="z", kind=kind, geometry=geometry, **values)


def disc(point: GeoPoint, radius_m: float) -> dict[str, Any]:
    return {"type": "circle", "center": {"lat": point.lat, "lon": point.lon}, "radius_m": radius_m}


def test_a_zone_active_only_after_the_drop_is_a_violation_of_the_return() -> None:
    points = [START, MID, END]
    windows = schedule(T0, [(60.0, 60.0), (60.0, 60.0)], turnaround_s=60.0)
    assert windows[1].outbound == (T0 + timedelta(seconds=60), T0 + timedelta(seconds=120))
    assert windows[1].inbound == (T0 + timedelta(seconds=180), T0 + timedelta(seconds=240))
    later = zone(
        ZoneKind.KEEP_OUT,
        disc(MID, 20.0),
        active_from=T0 + timedelta(seconds=200),
        active_until=T0 + timedelta(hours=1),
    )
    found = Airspace([later], START, BUFFERS).violations(points, windows)
    assert [(v.leg, v.direction) for v in found] == [(2, "return"), (1, "return")]


def test_a_zone_below_the_route_with_the_vertical_buffer_is_clear() -> None:
    under = zone(ZoneKind.KEEP_OUT, disc(MID, 20.0), ceiling_amsl_m=94.0)
    touching = zone(ZoneKind.KEEP_OUT, disc(MID, 20.0), ceiling_amsl_m=96.0)
    level = [
        START.model_copy(update={"alt_amsl": 100.0}),
        MID,
        END.model_copy(update={"alt_amsl": 100.0}),
    ]
    windows = schedule(T0, [(1.0, 1.0)] * 2, 0.0)
    assert Airspace([under], START, BUFFERS).violations(level, windows) == []
    assert Airspace([touching], START, BUFFERS).violations(level, windows) != []


def test_keep_in_areas_hold_every_leg_inside_their_edge() -> None:
    area = zone(ZoneKind.KEEP_IN, disc(MID, 150.0))
    windows = schedule(T0, [(1.0, 1.0)] * 2, 0.0)
    assert Airspace([area], START, BUFFERS).violations([START, MID, END], windows) == []
    small = zone(ZoneKind.KEEP_IN, disc(MID, 95.0))
    found = Airspace([small], START, BUFFERS).violations([START, MID, END], windows)
    assert {v.leg for v in found} == {1, 2} and "leaves the keep-in area" in found[0].message


def test_the_planner_finds_the_shortest_way_round_and_clears_the_buffer() -> None:
    blocker = zone(ZoneKind.KEEP_OUT, disc(MID, 30.0))
    route = plan_route([blocker], START, END, 100.0, BUFFERS)
    assert route[0] == START and route[-1] == END
    direct = distance_m(START, END)
    length = sum(distance_m(a, b) for a, b in zip(route, route[1:], strict=False))
    # Round a 40 m disc (30 m plus the buffer): longer than straight, far shorter than a detour.
    assert direct < length < direct + 40.0
    windows = schedule(T0, [(1.0, 1.0)] * (len(route) - 1), 0.0)
    assert Airspace([blocker], START, BUFFERS).violations(route, windows) == []


def test_the_planner_refuses_when_the_keep_in_area_is_too_low_or_walled_off() -> None:
    low = zone(ZoneKind.KEEP_IN, disc(MID, 200.0), ceiling_amsl_m=102.0)
    with pytest.raises(PlanError, match="no keep-in area allows 100 m AMSL"):
        plan_route([low], START, END, 100.0, BUFFERS)
    area = zone(ZoneKind.KEEP_IN, disc(MID, 200.0))
    wall = zone(
        ZoneKind.KEEP_OUT,
        {
            "type": "polygon",
            "vertices": [
                {"lat": 36.38395, "lon": 127.3630},
                {"lat": 36.38395, "lon": 127.3696},
                {"lat": 36.38405, "lon": 127.3696},
                {"lat": 36.38405, "lon": 127.3630},
            ],
        },
        id=2,
    )
    with pytest.raises(PlanError, match="no path at 100 m AMSL"):
        plan_route([area, wall], START, END, 100.0, BUFFERS)


def test_project_arrays_is_project_for_many_points() -> None:
    projection = LocalProjection.at(START)
    lats, lons = np.array([36.38, 36.39, START.lat]), np.array([127.36, 127.37, START.lon])
    north, east = projection.project_arrays(lats, lons)
    for i in range(3):
        assert (north[i], east[i]) == pytest.approx(projection.project(lats[i], lons[i]), abs=1e-6)
