"""Scenario 1 (and 8): a full delivery driven through the REST API only, real processes end to end.

With ``SKYDROP_E2E_AUTOPILOT`` set the same test flies the external
autopilot (PX4 SITL) on a flat route from its home instead of the simulator.
"""

from __future__ import annotations

import math

from skydrop_contracts.geo import GeoPoint, LocalProjection
from tests.support.system import GcsProcess, System, wait_until

from .conftest import (
    EXTERNAL,
    FLIGHT_TIMEOUT_S,
    assert_events_once_and_complete,
    kinds,
    launch,
    states,
    story,
    truth,
)

NOMINAL = [
    "ready",
    "takeoff",
    "enroute",
    "approach",
    "precision_landing",
    "landed",
    "releasing",
    "return_takeoff",
    "returning",
    "home_landing",
    "completed",
]


def distance_to_route_m(point: GeoPoint, route: list[GeoPoint]) -> float:
    """Horizontal distance from a point to the route's polyline, metres."""
    proj = LocalProjection.at(route[0])
    px, py = proj.project(point.lat, point.lon)
    best = math.inf
    legs = [proj.project(p.lat, p.lon) for p in route]
    for (ax, ay), (bx, by) in zip(legs, legs[1:], strict=False):
        dx, dy = bx - ax, by - ay
        t = max(0.0, min(1.0, ((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy or 1.0)))
        best = min(best, math.hypot(px - (ax + t * dx), py - (ay + t * dy)))
    return best


async def test_full_delivery_through_the_rest_api(system: System, gcs: GcsProcess) -> None:
    drone = await launch(system, gcs, "drone-1", external_ok=True)
    route = drone.route
    delivery = await gcs.api.plan_delivery(drone.vehicle.id, route)
    started = await gcs.api.start_delivery(delivery["id"])
    assert started["command"]["status"] == "pending"

    done = await gcs.api.wait_delivery(
        delivery["id"],
        lambda d: d["status"] in ("completed", "returned", "aborted", "failed"),
        "the delivery to end",
        FLIGHT_TIMEOUT_S,
        drone.processes,
    )
    assert (done["status"], done["parcel"]["status"]) == ("completed", "delivered"), story(done)
    assert states(done) == NOMINAL
    assert_events_once_and_complete(done)
    order = kinds(done)
    for earlier, later in [
        ("preflight", "mission_uploaded"),
        ("mission_uploaded", "waypoint_reached"),
        ("drop_decision", "parcel_released"),
        ("parcel_released", "delivery_confirmed"),
    ]:
        assert order.index(earlier) < order.index(later), (earlier, later, order)
    assert order.count("parcel_released") == 1
    reached = [e["body"]["index"] for e in done["events"] if e["kind"] == "waypoint_reached"]
    assert reached == [0, 1, 2, 0, 1, 2]

    [start] = [c for c in done["commands"] if c["action"] == "start"]
    assert start["status"] == "succeeded"

    track = [GeoPoint(lat=t["lat"], lon=t["lon"], alt_amsl=t["alt_amsl"]) for t in done["track"]]
    assert len(track) >= 10
    off_route = max(distance_to_route_m(p, route) for p in track)
    assert off_route < 15.0, f"the track leaves the route by {off_route:.1f} m"
    proj = LocalProjection.at(route[0])
    far = max(math.hypot(*proj.project(p.lat, p.lon)) for p in track)
    assert far > 0.9 * math.hypot(
        *proj.project(route[-1].lat, route[-1].lon)
    )  # it got to the destination

    # L(dp_n) by vision: the marker seen and tracked down, Figure 7's estimates, the landing figures.
    dest = [e for e in done["events"] if e["body"].get("point") == "destination"]
    dest_kinds = [e["kind"] for e in dest]
    assert "marker_detected" in dest_kinds, story(done)
    estimates = [e["body"] for e in dest if e["kind"] == "landing_estimate"]
    assert len(estimates) >= 5 and min(b["height_m"] for b in estimates) <= 0.5, estimates
    [result] = [e["body"] for e in done["events"] if e["kind"] == "landing_result"]
    assert result["method"] == "vision" and result["frames_detected"] > 0, result
    assert done["landing_result"]["method"] == "vision"  # stored with the delivery for the UI
    assert done["landing_error_m"] is not None and done["landing_error_m"] < 0.5
    [decision] = [e["body"] for e in done["events"] if e["kind"] == "drop_decision"]
    assert decision["go"], decision  # within the default 0.5 m of the marker estimate
    [confirmed] = [e["body"] for e in done["events"] if e["kind"] == "delivery_confirmed"]
    assert confirmed["snapshot_id"], confirmed  # the camera's picture confirms the drop
    picture = await gcs.api.admin.get(f"/api/deliveries/{done['id']}/snapshot.jpg")
    assert picture.status_code == 200 and picture.content[:2] == b"\xff\xd8"
    assert picture.headers["X-Snapshot-Reason"] == "delivery_confirmation"
    # On request, too (the UI's camera button): a fresh picture of the pad it stands on.
    await gcs.api.call("POST", f"/api/vehicles/{drone.vehicle.id}/snapshot")

    async def requested() -> bool:
        r = await gcs.api.admin.get(f"/api/vehicles/{drone.vehicle.id}/snapshot.jpg")
        return r.status_code == 200 and r.headers["X-Snapshot-Reason"] == "requested"

    await wait_until("a requested snapshot", requested, 30.0, [gcs.process, *drone.processes])

    if not EXTERNAL:
        world = await truth(drone.autopilot)
        marker = next(m for m in world["markers"] if m["name"] == "destination")
        home = next(m for m in world["markers"] if m["name"] == "home")
        [release] = world["releases"]
        off_marker = math.hypot(
            release["north_m"] - marker["north_m"], release["east_m"] - marker["east_m"]
        )
        assert off_marker < 0.4, f"the parcel was dropped {off_marker:.2f} m from the true marker"
        # L(dp_1) by vision too: the home pad has a marker in the default world.
        home_events = [e for e in done["events"] if e["body"].get("point") == "home"]
        assert "marker_detected" in [e["kind"] for e in home_events], story(done)
        # On the pad, as the landing bench counts it; its precision is the bench's to measure.
        # The last metre is flown on the last fix, so the GPS wander of those seconds is in it.
        d_n = world["position_ned_m"][0] - home["north_m"]
        d_e = world["position_ned_m"][1] - home["east_m"]
        h = math.radians(home["heading_deg"])
        along, across = (
            d_n * math.cos(h) + d_e * math.sin(h),
            -d_n * math.sin(h) + d_e * math.cos(h),
        )
        assert world["on_ground"] and max(abs(along), abs(across)) <= home["size_m"] / 2, (
            f"landed {math.hypot(d_n, d_e):.2f} m from the home marker, off its pad; "
            f"GPS error {world['gps_error_ned_m']}\n{story(done)}"
        )
