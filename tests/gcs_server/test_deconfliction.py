"""Strategic deconfliction: a start whose 4-D volume meets an active delivery's is refused, or told when."""

from __future__ import annotations

from datetime import UTC, datetime, timedelta
from typing import Any

from gcs_server.airspace.check import schedule
from gcs_server.airspace.deconfliction import Flight, Margins, first_meeting
from gcs_server.dispatch.planner import route
from gcs_server.flightplan.validation import FlightEnvelope, leg_times_s
from skydrop_contracts.geo import GeoPoint, LocalProjection
from tests.support.gcs import Gcs
from tests.support.gcs_client import HOME, expect

_FRAME = LocalProjection(HOME["lat"], HOME["lon"])
_ENVELOPE = FlightEnvelope(1260.0, 10.0, 2.5, 1.5, 20.0, 60.0)
_T0 = datetime(2030, 6, 1, 12, tzinfo=UTC)


def _at(north: float, east: float, alt: float) -> GeoPoint:
    lat, lon = _FRAME.reproject(north, east)
    return GeoPoint(lat=lat, lon=lon, alt_amsl=alt)


def _route(
    start: tuple[float, float], end: tuple[float, float], cruise_m: float = 30.0
) -> list[GeoPoint]:
    return route(_at(*start, 72.0), _at(*end, 80.0), cruise_m)


def _flight(delivery_id: int, points: list[GeoPoint], departure: datetime) -> Flight:
    return Flight(delivery_id, points, schedule(departure, leg_times_s(points, _ENVELOPE), 60.0))


def test_volumes_meet_only_when_close_in_plan_in_height_and_in_time() -> None:
    margins = Margins(horizontal_m=25.0, vertical_m=10.0, time_s=30.0)
    north = _route((0, 0), (500, 0))
    across = _route((250, -250), (250, 250))
    meeting = first_meeting(_flight(2, across, _T0), [_flight(1, north, _T0)], margins)
    assert meeting is not None and meeting.other_id == 1
    # Where the two cruise legs cross, at the cruise altitude.
    crossing = _at(250, 0, 110)
    assert abs(meeting.lat - crossing.lat) < 1e-5 and abs(meeting.lon - crossing.lon) < 1e-5
    assert meeting.alt_amsl == 110.0
    # The windows are widened by the 30 s margin.
    assert _T0 - timedelta(seconds=30) <= meeting.at < _T0 + timedelta(minutes=2)
    # Parallel 60 m apart: clear of two 25 m half-widths.
    beside = _route((0, 60), (500, 60))
    assert first_meeting(_flight(3, beside, _T0), [_flight(1, north, _T0)], margins) is None
    # Crossing 25 m higher is clear of two 10 m half-heights; 15 m higher is not.
    others = [_flight(1, north, _T0)]
    assert (
        first_meeting(_flight(4, _route((250, -250), (250, 250), 55.0), _T0), others, margins)
        is None
    )
    assert first_meeting(_flight(5, _route((250, -250), (250, 250), 45.0), _T0), others, margins)
    # Long after the other delivery is home, the same crossing is free.
    later = _T0 + timedelta(minutes=30)
    assert first_meeting(_flight(2, across, later), [_flight(1, north, _T0)], margins) is None


def _points(route_points: list[GeoPoint]) -> list[dict[str, Any]]:
    return [p.model_dump() for p in route_points]


async def test_a_crossing_start_is_a_409_naming_the_other_delivery_and_when_asked_the_earliest_start(
    gcs: Gcs,
) -> None:
    north = _route((0, 0), (500, 0))
    across = _route((250, -250), (250, 250))
    far = _route((0, 3000), (500, 3000))
    first = await gcs.create_delivery(points=_points(north))
    crossing = await gcs.create_delivery(points=_points(across))
    elsewhere = await gcs.create_delivery(points=_points(far))
    expect(await gcs.operator.post(f"/api/deliveries/{first['id']}/start"), 202)

    refused = expect(await gcs.operator.post(f"/api/deliveries/{crossing['id']}/start"), 409)
    assert refused["detail"].startswith(
        f"delivery {crossing['id']} would meet delivery {first['id']} near"
    )
    assert refused["other_delivery_id"] == first["id"] and refused["alt_amsl"] == 110.0
    assert "earliest_start_at" not in refused
    asked = expect(
        await gcs.operator.post(
            f"/api/deliveries/{crossing['id']}/start", params={"earliest": "true"}
        ),
        409,
    )
    earliest = datetime.fromisoformat(asked["earliest_start_at"])
    # The other delivery flies the crossing out and back: the start waits for its return.
    assert earliest > datetime.now(UTC) + timedelta(minutes=2)
    assert (
        expect(await gcs.viewer.get(f"/api/deliveries/{crossing['id']}"), 200)["status"]
        == "planned"
    )
    # A delivery far away starts at once.
    expect(await gcs.operator.post(f"/api/deliveries/{elsewhere['id']}/start"), 202)
