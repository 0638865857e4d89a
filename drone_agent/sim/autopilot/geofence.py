"""PX4's geofence: the fence mission type's items, the breach check and the breach actions.

As PX4 main (v1.17) does it (``navigator/geofence.cpp``, ``Navigator::geofence_breach_check``,
``commander/failsafe/failsafe.cpp``, ``HealthAndArmingChecks/checks/geofenceCheck.cpp``):

* Items (``check_fence_item``): MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION/EXCLUSION (param1:
  the polygon's vertex count, each vertex one item, fewer than 3 refused with
  MAV_MISSION_ERROR as PX4's "Fence: too few vertices"), CIRCLE_INCLUSION/EXCLUSION (param1:
  radius) and FENCE_RETURN_POINT, in a global frame; at most 64 items (DM_KEY_FENCE_POINTS_MAX,
  more is MAV_MISSION_NO_SPACE). Areas are columns: PX4 keeps no altitude per area.
* Load (``Geofence::_updateFence``, when a completed transfer changes the fence's id, armed or
  not: ``mavlink_mission.cpp`` takes a fence upload in flight): every area but one home breaks
  ("Geofence invalid, doesn't contain Home position") and, flying with a GF_ACTION, one the
  vehicle breaks where it is ("Geofence invalid, doesn't contain current vehicle position"),
  both critical; the items stay stored as uploaded. So a keep-out zone uploaded around the
  vehicle in flight is never breached; one ahead is, at its edge.
* Breach (every 200 ms, on the estimated global position, GF_SOURCE 0; PX4 main has no
  GF_PREDICT: "we no longer predict ahead of the vehicle"): outside any inclusion area, inside
  any exclusion area (every area must pass: with two inclusion areas the vehicle must be in
  both), farther than GF_MAX_HOR_DIST from home or higher than GF_MAX_VER_DIST above it (0: off).
* Action (GF_ACTION, on the breach's rising edge while armed and in the air; 0 none, no
  breach at all): "Geofence: approaching or outside geofence" (critical), then 1 warning only,
  2 Hold (loiter where the vehicle is, not at its braking point), 3 Return, 4 flight
  termination (motors off: the vehicle falls), 5 Land, each with "Failsafe activated".
  PX4 clears hold/return/land on the next mode change; termination never clears.
* Hold keeps a loiter the vehicle is "established on" (``is_established_on_loiter``: a loiter
  setpoint within NAV_ACC_RAD + NAV_LOITER_RAD, 80 m for a fixed wing's orbit): a multicopter
  flying a go-to (a reposition in Hold) to a point within ~80 m flies on to it, through the
  zone. Checked against PX4 SITL (SIH): it does.
* Return and Land wait COM_FAIL_ACT_T (5 s) in Hold first (``FailsafeBase``, the user takeover
  ``Auto`` every geofence action but Hold and termination has): "Failsafe activated: entering
  Hold for 5 seconds", then "Failsafe activated" and the action; a mode change by the operator
  or the breach clearing meanwhile cancels it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import common as mav

from drone_agent.sim.autopilot.context import FlightContext, Say
from drone_agent.sim.autopilot.mission import MissionItem
from drone_agent.sim.autopilot.modes import NavState
from drone_agent.sim.autopilot.navigator import Navigator, Reposition
from drone_agent.sim.autopilot.params import ParamTable

if TYPE_CHECKING:
    from drone_agent.sim.autopilot.commander import Commander
    from skydrop_contracts.geo import LocalProjection

#: PX4's dataman capacity per mission type (DM_KEY_FENCE_POINTS_MAX, DM_KEY_SAFE_POINTS_MAX).
MAX_ITEMS = {mav.MAV_MISSION_TYPE_FENCE: 64, mav.MAV_MISSION_TYPE_RALLY: 32}
CHECK_INTERVAL_S = 0.2
POLYGONS = (
    mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
    mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
)
CIRCLES = (mav.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, mav.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION)
INCLUSIONS = (
    mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
    mav.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
)
_GLOBAL_FRAMES = (
    mav.MAV_FRAME_GLOBAL,
    mav.MAV_FRAME_GLOBAL_INT,
    mav.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
)
BREACH_TEXT = "Geofence: approaching or outside geofence"
_ACTIONS = {2: NavState.AUTO_LOITER, 3: NavState.AUTO_RTL, 5: NavState.AUTO_LAND}
_TERMINATE = 4


def check_fence_item(
    seq: int,
    frame: int,
    command: int,
    params: tuple[float, float, float, float],
    x: float,
    y: float,
    z: float,
    int_mode: bool,
) -> tuple[int, MissionItem | None]:
    """PX4's verdict on one uploaded fence item: (MAV_MISSION_RESULT, item if accepted).

    A non-fence command in a fence transfer is refused (MAV_MISSION_UNSUPPORTED); PX4 would
    store it and its geofence would ignore it."""
    if frame not in _GLOBAL_FRAMES:
        return mav.MAV_MISSION_UNSUPPORTED_FRAME, None
    if command not in (*POLYGONS, *CIRCLES, mav.MAV_CMD_NAV_FENCE_RETURN_POINT):
        return mav.MAV_MISSION_UNSUPPORTED, None
    if command in POLYGONS and int(params[0] + 0.5) < 3:
        return mav.MAV_MISSION_ERROR, None  # "Fence: too few vertices"
    if command in CIRCLES and not params[0] > 0.0:
        return mav.MAV_MISSION_INVALID_PARAM1, None
    lat, lon = (x * 1e-7, y * 1e-7) if int_mode else (x, y)
    item = MissionItem(
        seq=seq,
        frame=frame,
        command=command,
        autocontinue=0,
        params=params,
        lat=lat,
        lon=lon,
        alt=z,
        x_raw=int(x),
        y_raw=int(y),
    )
    return mav.MAV_MISSION_ACCEPTED, item


@dataclass(frozen=True)
class FenceArea:
    """A polygon (``vertices``, world NE metres) or a circle (``center``, ``radius_m``)."""

    command: int
    vertices: tuple[tuple[float, float], ...] = ()
    center: tuple[float, float] = (0.0, 0.0)
    radius_m: float = 0.0

    @property
    def inclusion(self) -> bool:
        return self.command in INCLUSIONS

    def contains(self, north_m: float, east_m: float) -> bool:
        if self.command in CIRCLES:
            return math.hypot(north_m - self.center[0], east_m - self.center[1]) <= self.radius_m
        inside = False  # PNPOLY, as Geofence::insidePolygon
        v = self.vertices
        j = len(v) - 1
        for i in range(len(v)):
            (ni, ei), (nj, ej) = v[i], v[j]
            if (ei > east_m) != (ej > east_m) and north_m < (nj - ni) * (east_m - ei) / (
                ej - ei
            ) + ni:
                inside = not inside
            j = i
        return inside

    def passes(self, north_m: float, east_m: float) -> bool:
        return self.contains(north_m, east_m) == self.inclusion


def areas_of(items: list[MissionItem], projection: LocalProjection) -> list[FenceArea] | None:
    """The fence's areas; None when a polygon's vertices do not add up (PX4: import error)."""
    areas: list[FenceArea] = []
    i = 0
    while i < len(items):
        item = items[i]
        if item.command in CIRCLES:
            areas.append(
                FenceArea(
                    item.command,
                    center=projection.project(item.lat, item.lon),
                    radius_m=item.params[0],
                )
            )
            i += 1
        elif item.command in POLYGONS:
            count = int(item.params[0] + 0.5)
            group = items[i : i + count]
            if len(group) < count or any(
                g.command != item.command or int(g.params[0] + 0.5) != count for g in group
            ):
                return None
            areas.append(
                FenceArea(item.command, tuple(projection.project(g.lat, g.lon) for g in group))
            )
            i += count
        else:
            i += 1  # the return point: not an area
    return areas


class Geofence:
    def __init__(self, params: ParamTable, projection: LocalProjection, say: Say) -> None:
        self.params = params
        self.projection = projection
        self.say = say
        self.items: list[MissionItem] = []
        self.areas: list[FenceArea] = []
        self.breached = False
        self.terminated = False
        self.breaches: list[dict[str, float | int | str]] = []
        self._next_check_s = 0.0
        self._delayed: tuple[NavState, float] | None = None  # the action and when it starts

    def replace(self, items: list[MissionItem], ctx: FlightContext) -> bool:
        """Load an uploaded fence at once, as PX4's navigator does; False (and no fence) when it
        cannot be read."""
        self.items = list(items)
        areas = areas_of(items, self.projection)
        if areas is None:
            self.say(mav.MAV_SEVERITY_CRITICAL, "Geofence: import error")
            self.areas = []
            return False
        self.areas = [area for area in areas if self._loads(area, ctx)]
        return True

    def _loads(self, area: FenceArea, ctx: FlightContext) -> bool:
        """PX4's two checks of an area it loads; each failed one is said (both are made)."""
        home = ctx.home
        home_ok = home is None or area.passes(home.north_m, home.east_m)
        if not home_ok:
            self.say(mav.MAV_SEVERITY_CRITICAL, "Geofence invalid, doesn't contain Home position")
        n, e, _ = ctx.position_m
        flying = int(self.params["GF_ACTION"]) != 0 and not ctx.landed
        here_ok = not flying or area.passes(n, e)
        if not here_ok:
            self.say(
                mav.MAV_SEVERITY_CRITICAL,
                "Geofence invalid, doesn't contain current vehicle position",
            )
        return home_ok and here_ok

    def violation(self, ctx: FlightContext) -> str | None:
        """What the position breaks, or None inside the fence."""
        n, e, _ = ctx.position_m
        for area in self.areas:
            if not area.passes(n, e):
                return "inclusion" if area.inclusion else "exclusion"
        home = ctx.home
        if home is None:
            return None
        max_hor, max_ver = self.params["GF_MAX_HOR_DIST"], self.params["GF_MAX_VER_DIST"]
        if max_hor > 0 and ctx.horizontal_distance_m(home.north_m, home.east_m) >= max_hor:
            return "max_horizontal_distance"
        if max_ver > 0 and ctx.alt_amsl - home.alt_amsl >= max_ver:
            return "max_altitude"
        return None

    def update(self, ctx: FlightContext, commander: Commander, navigator: Navigator) -> None:
        if ctx.time_s < self._next_check_s:
            return
        self._next_check_s = ctx.time_s + CHECK_INTERVAL_S
        action = int(self.params["GF_ACTION"])
        what = self.violation(ctx) if action != 0 else None
        rising = what is not None and not self.breached
        self.breached = what is not None
        self._delayed_action(ctx, commander)
        if not rising or not ctx.armed or ctx.landed:
            return
        assert what is not None
        n, e, _ = ctx.position_m
        lat, lon = self.projection.reproject(n, e)
        self.breaches.append(
            {"time_s": ctx.time_s, "lat": lat, "lon": lon, "what": what, "action": action}
        )
        self.say(mav.MAV_SEVERITY_CRITICAL, BREACH_TEXT)
        state = _ACTIONS.get(action)
        if state is None and action != _TERMINATE:
            return  # 1, and any value PX4 does not know: a warning
        if state is None:
            self.say(mav.MAV_SEVERITY_CRITICAL, "Failsafe activated")
            self.terminated = True
            commander.disarm(ctx, forced=True, reason="flight termination (geofence)")
            return
        hold = state is NavState.AUTO_LOITER
        delay = self.params["COM_FAIL_ACT_T"]
        if not hold and delay > 0.1:
            self.say(
                mav.MAV_SEVERITY_CRITICAL,
                f"Failsafe activated: entering Hold for {int(delay + 0.5)} seconds",
            )
            self._delayed = (state, ctx.time_s + delay)
            if commander.nav_state is not NavState.AUTO_LOITER:  # Hold where it brakes
                commander.set_mode(NavState.AUTO_LOITER, ctx)
            return
        self.say(mav.MAV_SEVERITY_CRITICAL, "Failsafe activated")
        if hold and self._established(commander, navigator, ctx):
            return  # PX4 loiters on at the loiter it is established on: a go-to flies on
        commander.set_mode(state, ctx)
        if hold:
            # PX4 repositions to where the breach was seen, not to the Hold's braking point.
            navigator.reposition = Reposition(n, e, ctx.alt_amsl, math.nan, math.nan)

    def _established(self, commander: Commander, navigator: Navigator, ctx: FlightContext) -> bool:
        """PX4's ``is_established_on_loiter`` for the setpoint Hold flies now: a reposition's point
        within NAV_ACC_RAD + |NAV_LOITER_RAD| of the vehicle."""
        r = navigator.reposition
        if commander.nav_state is not NavState.AUTO_LOITER or r is None:
            return False
        reach = self.params["NAV_ACC_RAD"] + abs(self.params["NAV_LOITER_RAD"])
        return ctx.horizontal_distance_m(r.north_m, r.east_m) <= reach

    def _delayed_action(self, ctx: FlightContext, commander: Commander) -> None:
        """Start the action COM_FAIL_ACT_T held back, unless the breach cleared or the operator
        changed modes meanwhile."""
        if self._delayed is None:
            return
        state, due_s = self._delayed
        if not self.breached or commander.nav_state is not NavState.AUTO_LOITER or not ctx.armed:
            self._delayed = None
        elif ctx.time_s >= due_s:
            self._delayed = None
            self.say(mav.MAV_SEVERITY_CRITICAL, "Failsafe activated")
            commander.set_mode(state, ctx)
