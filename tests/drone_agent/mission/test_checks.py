"""Pre-flight and drop go/no-go: each rule decides on its own and says why."""

from __future__ import annotations

from dataclasses import replace

import pytest

from drone_agent.mission.checks import (
    drop_decision,
    only_home_elsewhere,
    preflight,
    still_settling,
)
from drone_agent.mission.context import Delivery
from drone_agent.vehicle.base import VehicleState
from skydrop_contracts.enums import GpsFix

from ..conftest import DESTINATION, HOME, assignment, fast_settings, offset

SETTINGS = fast_settings()
DELIVERY = Delivery.plan(assignment(), SETTINGS)
READY = VehicleState(
    connected=True,
    armable=True,
    position=HOME,
    home=HOME,
    battery_pct=90.0,
    gps_fix=GpsFix.FIX_3D,
    gps_satellites=12,
    landed_known=True,
)
ON_ROOF = replace(READY, position=DESTINATION, range_m=0.15, battery_pct=70.0)


def failed(decision) -> set[str]:  # type: ignore[no-untyped-def]
    return {c.name for c in decision.checks if not c.ok}


def test_preflight_passes_on_a_healthy_vehicle() -> None:
    d = preflight(READY, DELIVERY, SETTINGS)
    assert d.go and failed(d) == set()


@pytest.mark.parametrize(
    ("change", "check"),
    [
        ({"connected": False}, "autopilot_connected"),
        ({"armable": False}, "autopilot_armable"),
        ({"armable": None}, "autopilot_armable"),
        ({"gps_fix": GpsFix.FIX_2D}, "gps_3d_fix"),
        ({"gps_satellites": 3}, "gps_3d_fix"),
        ({"home": None}, "home_set"),
        ({"home": offset(50, 0, 72)}, "home_at_start_point"),
        ({"position": offset(50, 0, 72)}, "at_start_point"),
        ({"position": None}, "at_start_point"),
        ({"battery_pct": 30.0}, "battery"),
        ({"battery_pct": None}, "battery"),
    ],
)
def test_preflight_fails_on_each_rule(change: dict[str, object], check: str) -> None:
    d = preflight(replace(READY, **change), DELIVERY, SETTINGS)  # type: ignore[arg-type]
    assert not d.go and failed(d) == {check}
    assert any(check in line for line in d.failed())


def test_the_vehicle_on_dp_1_with_its_home_elsewhere_fails_only_on_home() -> None:
    """Back from a delivery on a PX4 that made the roof its home: the vehicle stands on dp_1,
    its home does not, and only the home check says so (the agent can set it right)."""
    d = preflight(replace(READY, home=DESTINATION), DELIVERY, SETTINGS)
    assert failed(d) == {"home_at_start_point"} and only_home_elsewhere(d)
    away = preflight(replace(READY, position=DESTINATION, home=DESTINATION), DELIVERY, SETTINGS)
    assert failed(away) == {"at_start_point", "home_at_start_point"}
    assert not only_home_elsewhere(away)


def test_preflight_refuses_a_parcel_above_the_payload() -> None:
    heavy = Delivery.plan(assignment(weight_kg=5.5), SETTINGS)
    assert failed(preflight(READY, heavy, SETTINGS)) == {"payload"}


def test_drop_goes_on_the_marker() -> None:
    d = drop_decision(ON_ROOF, DELIVERY, DESTINATION, SETTINGS, None)
    assert d.go, d.failed()


@pytest.mark.parametrize(
    ("change", "check"),
    [
        ({"in_air": True}, "on_ground"),
        ({"position": offset(80.6, 60, 84)}, "on_marker"),  # ~0.6 m off, tolerance 0.5 m
        ({"position": DESTINATION.model_copy(update={"alt_amsl": 72.0})}, "on_roof_altitude"),
        ({"range_m": 3.0}, "range_finder"),
        ({"range_m": None}, "range_finder"),
        ({"battery_pct": 27.0}, "battery_return"),
    ],
)
def test_drop_is_no_go_on_each_rule(change: dict[str, object], check: str) -> None:
    d = drop_decision(replace(ON_ROOF, **change), DELIVERY, DESTINATION, SETTINGS, None)  # type: ignore[arg-type]
    assert not d.go and failed(d) == {check}


def test_drop_is_no_go_after_a_long_link_loss_only_under_the_return_policy() -> None:
    assert failed(drop_decision(ON_ROOF, DELIVERY, DESTINATION, SETTINGS, 31.0)) == {"gcs_link"}
    assert drop_decision(ON_ROOF, DELIVERY, DESTINATION, SETTINGS, 29.0).go
    relaxed = fast_settings(link_loss={"policy": "continue"})
    assert drop_decision(ON_ROOF, DELIVERY, DESTINATION, relaxed, 1e6).go


def test_drop_judges_on_the_marker_by_the_touchdown_not_by_the_wandering_gps() -> None:
    drifted = replace(ON_ROOF, position=offset(80.6, 60, 84))  # GPS wandered 0.6 m since touchdown
    assert drop_decision(drifted, DELIVERY, DESTINATION, SETTINGS, None, touchdown_error_m=0.1).go
    missed = drop_decision(ON_ROOF, DELIVERY, DESTINATION, SETTINGS, None, touchdown_error_m=0.7)
    assert failed(missed) == {"on_marker"}
    assert "at touchdown" in next(c.detail for c in missed.checks if c.name == "on_marker")


def test_preflight_waits_for_a_fresh_link_but_not_for_a_real_shortage() -> None:
    unreported = replace(READY, battery_pct=None)
    assert still_settling(preflight(unreported, DELIVERY, SETTINGS), unreported)
    low = replace(READY, battery_pct=20.0)
    assert not still_settling(preflight(low, DELIVERY, SETTINGS), low)
    no_fix = replace(READY, gps_fix=None)
    assert still_settling(preflight(no_fix, DELIVERY, SETTINGS), no_fix)
    # A fresh PX4 refuses to arm until its EKF has a heading: the start would be DENIED.
    unarmable = replace(READY, armable=False)
    assert still_settling(preflight(unarmable, DELIVERY, SETTINGS), unarmable)
