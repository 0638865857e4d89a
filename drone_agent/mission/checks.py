"""The two go/no-go decisions: pre-flight (before READY and at start) and the parcel drop.

Pure functions of the vehicle state and the settings, so every rule is
unit-tested. Each returns every check with its value and limit, and the GCS
stores them with the delivery (``PREFLIGHT`` / ``DROP_DECISION`` events).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from skydrop_contracts.enums import GpsFix
from skydrop_contracts.geo import GeoPoint, distance_m

from ..config import AgentSettings
from ..vehicle.base import VehicleState
from . import mapping
from .context import Delivery

#: Checks a freshly booted vehicle passes by itself after a while: pre-flight waits for them.
SETTLING_CHECKS = frozenset({"autopilot_connected", "autopilot_armable", "gps_3d_fix", "home_set"})
AT_START_POINT = "at_start_point"
HOME_AT_START_POINT = "home_at_start_point"
GOOD_FIXES = frozenset({GpsFix.FIX_3D, GpsFix.DGPS, GpsFix.RTK_FLOAT, GpsFix.RTK_FIXED})


@dataclass(frozen=True, slots=True)
class Check:
    name: str
    ok: bool
    detail: str


@dataclass(frozen=True, slots=True)
class Decision:
    checks: tuple[Check, ...]

    @property
    def go(self) -> bool:
        return all(c.ok for c in self.checks)

    def failed(self) -> list[str]:
        return [f"{c.name}: {c.detail}" for c in self.checks if not c.ok]

    def as_body(self) -> dict[str, object]:
        return {"go": self.go, "checks": [asdict(c) for c in self.checks]}


def battery_needed_pct(path_m: float, landings: int, settings: AgentSettings) -> float:
    """Battery to fly ``path_m`` plus ``landings`` take-off/landing overheads, with the reserve."""
    p = settings.preflight
    flight_s = path_m / settings.flight.cruise_speed_m_s + p.overhead_s * landings / 2
    return p.battery_reserve_pct + 100.0 * flight_s / p.flight_time_s


def _battery_check(
    name: str, have: float | None, path_m: float, landings: int, settings: AgentSettings
) -> Check:
    needed = battery_needed_pct(path_m, landings, settings)
    shown = "unknown" if have is None else f"{have:.0f}"
    detail = f"{shown} % for {path_m:.0f} m (need {min(needed, 999):.0f} % incl. {settings.preflight.battery_reserve_pct:.0f} % reserve)"
    return Check(name, have is not None and have >= needed, detail)


def only_home_elsewhere(decision: Decision) -> bool:
    """Every check passes but PX4's home: the vehicle stands at dp_1, its home is somewhere else
    (it armed elsewhere last, or was carried): setting home to dp_1 fixes it."""
    return [c.name for c in decision.checks if not c.ok] == [HOME_AT_START_POINT]


def still_settling(decision: Decision, state: VehicleState) -> bool:
    """A failed check may yet pass by itself: a fresh link's fix and home, the first battery report."""
    failed = {c.name for c in decision.checks if not c.ok}
    return bool(failed & SETTLING_CHECKS) or ("battery" in failed and state.battery_pct is None)


def preflight(state: VehicleState, delivery: Delivery, settings: AgentSettings) -> Decision:
    p = settings.preflight
    checks = [
        Check(
            "autopilot_connected",
            state.connected,
            "connected" if state.connected else "no autopilot",
        ),
        # PX4 refuses to arm (and the start fails) until its own checks pass: its EKF's heading
        # and position a while after boot, sensors, failsafes. Its messages say which one.
        Check(
            "autopilot_armable",
            state.armable is True,
            "pre-arm checks pass"
            if state.armable
            else "pre-arm state not reported"
            if state.armable is None
            else "the autopilot's pre-arm checks fail",
        ),
    ]
    fix_ok = state.gps_fix in GOOD_FIXES and (state.gps_satellites or 0) >= p.min_satellites
    checks.append(
        Check(
            "gps_3d_fix",
            fix_ok,
            f"fix {state.gps_fix}, {state.gps_satellites} satellites (need 3D, {p.min_satellites})",
        )
    )
    start = delivery.home
    pos = state.position
    if pos is None:
        checks.append(Check(AT_START_POINT, False, "no position"))
    else:
        offset = distance_m(pos, start)
        checks.append(
            Check(
                AT_START_POINT,
                offset <= p.start_radius_m,
                f"vehicle {offset:.1f} m from dp_1 (limit {p.start_radius_m:.0f} m)",
            )
        )
    home = state.home
    checks.append(Check("home_set", home is not None, "home set" if home else "no home position"))
    if home is not None:
        # A return to launch flies to PX4's home, so it must be the base the delivery starts from.
        offset = distance_m(home, start)
        checks.append(
            Check(
                HOME_AT_START_POINT,
                offset <= p.start_radius_m,
                f"autopilot home {offset:.1f} m from dp_1 (limit {p.start_radius_m:.0f} m)",
            )
        )
    route_m = mapping.path_length_m(delivery.outbound_items, delivery.home) + mapping.path_length_m(
        delivery.inbound_items, delivery.destination
    )
    checks.append(_battery_check("battery", state.battery_pct, route_m, 2, settings))
    weight = delivery.assignment.parcel.weight_kg
    checks.append(
        Check(
            "payload",
            weight <= p.max_payload_kg,
            f"parcel {weight:.2f} kg (max {p.max_payload_kg:.2f} kg)",
        )
    )
    return Decision(tuple(checks))


def drop_decision(
    state: VehicleState,
    delivery: Delivery,
    marker: GeoPoint,
    settings: AgentSettings,
    gcs_link_down_s: float | None,
    touchdown_error_m: float | None = None,
) -> Decision:
    """Release the parcel only on the marker, on the roof, with enough battery to come back.

    ``touchdown_error_m``: how far from ``marker`` the vehicle touched down. On the ground it
    does not move, but its GPS position keeps wandering (and the marker estimate was made
    in the frame of the moment): the touchdown figure is the one that says where it is.
    """
    d = settings.drop
    tolerance = delivery.assignment.landing.drop_tolerance_m
    checks = [
        Check(
            "on_ground",
            not state.in_air,
            "on the ground" if not state.in_air else "still in the air",
        )
    ]
    pos = state.position
    if pos is None:
        checks.append(Check("on_marker", False, "no position"))
    else:
        error = distance_m(pos, marker) if touchdown_error_m is None else touchdown_error_m
        checks.append(
            Check(
                "on_marker",
                error <= tolerance,
                f"{error:.2f} m from the marker"
                + (" at touchdown" if touchdown_error_m is not None else "")
                + f" (tolerance {tolerance:.2f} m)",
            )
        )
        dz = abs(pos.alt_amsl - delivery.destination.alt_amsl)
        checks.append(
            Check(
                "on_roof_altitude",
                dz <= d.roof_alt_tolerance_m,
                f"{dz:.1f} m from dp_n's altitude (limit {d.roof_alt_tolerance_m:.1f} m)",
            )
        )
    rng = state.range_m
    checks.append(
        Check(
            "range_finder",
            rng is not None and rng <= d.landed_range_max_m,
            f"range {'none' if rng is None else f'{rng:.2f} m'} (landed reads below {d.landed_range_max_m:.2f} m)",
        )
    )
    back_m = mapping.path_length_m(delivery.inbound_items, delivery.destination)
    checks.append(_battery_check("battery_return", state.battery_pct, back_m, 1, settings))
    ll = settings.link_loss
    if ll.policy == "return_home":
        ok = gcs_link_down_s is None or gcs_link_down_s <= ll.return_after_s
        detail = (
            "up"
            if gcs_link_down_s is None
            else f"down {gcs_link_down_s:.0f} s (limit {ll.return_after_s:.0f} s)"
        )
        checks.append(Check("gcs_link", ok, detail))
    return Decision(tuple(checks))
