"""QGroundControl ``.plan`` files (JSON, ``fileType: "Plan"``) to and from delivery points.

Mapping (docs/architecture.md, ``M = {T(dp_1), W(dp_2), …, L(dp_n)}``):

- ``mission.plannedHomePosition`` ``[lat, lon, alt AMSL]`` is ``dp_1``, the start pad;
- a ``MAV_CMD_NAV_TAKEOFF`` (22) item says "take off at the start": its own
  position is not a delivery point (export gives it the start's position and
  the altitude of ``dp_2`` as its climb target);
- each ``MAV_CMD_NAV_WAYPOINT`` (16) is a delivery point;
- a ``MAV_CMD_NAV_LAND`` (21), if present, is the last item and ``dp_n``;
  otherwise the last waypoint is.

Altitude frames: ``MAV_FRAME_GLOBAL`` (0) and ``_INT`` (5) are AMSL as they
are; ``MAV_FRAME_GLOBAL_RELATIVE_ALT`` (3) and ``_INT`` (6) are relative to the
planned home and converted. Terrain frames, ComplexItems (surveys, corridor
scans) and other commands are refused with the item named: a delivery route
is a plain path. Export writes AMSL (frame 0, ``AltitudeMode`` 2 "absolute").
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from skydrop_contracts.geo import GeoPoint

from .validation import RouteError, to_points

NAV_WAYPOINT, NAV_LAND, NAV_TAKEOFF = 16, 21, 22
FRAME_GLOBAL, FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_INT, FRAME_GLOBAL_RELATIVE_ALT_INT = (
    0,
    3,
    5,
    6,
)
_AMSL_FRAMES = (FRAME_GLOBAL, FRAME_GLOBAL_INT)
_RELATIVE_FRAMES = (FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_RELATIVE_ALT_INT)
_TERRAIN_FRAMES = (10, 11)
_COMMAND_NAMES = {
    16: "waypoint",
    17: "loiter unlimited",
    18: "loiter turns",
    19: "loiter time",
    20: "return to launch",
    21: "land",
    22: "takeoff",
    84: "VTOL takeoff",
    85: "VTOL land",
    93: "delay",
    112: "condition delay",
    177: "jump",
    178: "change speed",
    183: "set servo",
    189: "land start",
    201: "set ROI",
    206: "camera trigger distance",
    530: "camera mode",
    2000: "image start capture",
}
MAV_AUTOPILOT_PX4 = 12
MAV_TYPE_HEXAROTOR = 13
ALTITUDE_MODE_ABSOLUTE = 2  # QGroundControlQmlGlobal::AltitudeModeAbsolute (MAV_FRAME_GLOBAL)


def _number(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise RouteError(f"{what} must be a finite number, got {value!r}")
    return float(value)


def _mission(plan: Any) -> dict[str, Any]:
    if not isinstance(plan, dict) or plan.get("fileType") != "Plan":
        raise RouteError(
            'not a QGroundControl plan: expected a JSON object with "fileType": "Plan"'
        )
    mission = plan.get("mission")
    if not isinstance(mission, dict) or not isinstance(mission.get("items"), list):
        raise RouteError('the plan has no "mission" with an "items" list')
    return mission


def _home(mission: dict[str, Any]) -> tuple[float, float, float]:
    home = mission.get("plannedHomePosition")
    if not isinstance(home, list) or len(home) != 3:
        raise RouteError(
            'the plan needs "mission.plannedHomePosition" as [lat, lon, alt AMSL]: it is the start point'
        )
    lat, lon, alt = (_number(value, "plannedHomePosition") for value in home)
    return lat, lon, alt


def _item_position(item: dict[str, Any], label: str, home_alt: float) -> tuple[float, float, float]:
    params = item.get("params")
    if not isinstance(params, list) or len(params) != 7:
        raise RouteError(f"{label}: params must be a list of 7 values")
    frame = item.get("frame")
    lat = _number(params[4], f"{label}: latitude (params[4])")
    lon = _number(params[5], f"{label}: longitude (params[5])")
    alt = _number(params[6], f"{label}: altitude (params[6])")
    if frame in _AMSL_FRAMES:
        return lat, lon, alt
    if frame in _RELATIVE_FRAMES:
        return lat, lon, home_alt + alt
    if frame in _TERRAIN_FRAMES:
        raise RouteError(
            f"{label}: terrain-relative altitude (frame {frame}) is not supported; use AMSL or relative to home"
        )
    raise RouteError(f"{label}: frame {frame!r} is not a global frame (0, 3, 5 or 6)")


def points_from_plan(plan: Any) -> list[GeoPoint]:
    """The delivery points of a parsed ``.plan`` document; RouteError says what is wrong and where."""
    mission = _mission(plan)
    home_lat, home_lon, home_alt = _home(mission)
    triples: list[tuple[float, float, float]] = [(home_lat, home_lon, home_alt)]
    items = mission["items"]
    for number, item in enumerate(items, start=1):
        label = f"mission item {number}"
        if not isinstance(item, dict):
            raise RouteError(f"{label}: not an object")
        if item.get("type") == "ComplexItem":
            pattern = item.get("complexItemType", "complex item")
            raise RouteError(
                f"{label}: a {pattern} cannot be a delivery route; use simple waypoints"
            )
        if item.get("type") != "SimpleItem":
            raise RouteError(f"{label}: unknown item type {item.get('type')!r}")
        command = item.get("command")
        if command == NAV_TAKEOFF:
            if number != 1:
                raise RouteError(f"{label}: takeoff must be the first item")
            continue
        if command not in (NAV_WAYPOINT, NAV_LAND):
            name = _COMMAND_NAMES.get(command) if isinstance(command, int) else None
            described = f"command {command!r}" + (f" ({name})" if name else "")
            raise RouteError(
                f"{label}: {described} is not supported; a route has takeoff (22), waypoints (16) and land (21)"
            )
        if command == NAV_LAND and number != len(items):
            raise RouteError(f"{label}: land must be the last item")
        triples.append(_item_position(item, label, home_alt))
    return to_points(triples, where="delivery point")


def _item(
    command: int, point: GeoPoint, jump_id: int, params: Sequence[float | None]
) -> dict[str, Any]:
    return {
        "type": "SimpleItem",
        "autoContinue": True,
        "command": command,
        "doJumpId": jump_id,
        "frame": FRAME_GLOBAL,
        "params": [*params, point.lat, point.lon, point.alt_amsl],
        "Altitude": point.alt_amsl,
        "AltitudeMode": ALTITUDE_MODE_ABSOLUTE,
        "AMSLAltAboveTerrain": None,
    }


def _plan(
    mission_items: list[dict[str, Any]],
    home: GeoPoint,
    cruise_speed_m_s: float,
    fence: dict[str, Any] | None,
) -> dict[str, Any]:
    return {
        "fileType": "Plan",
        "version": 1,
        "groundStation": "Skydrop",
        "mission": {
            "version": 2,
            "firmwareType": MAV_AUTOPILOT_PX4,
            "vehicleType": MAV_TYPE_HEXAROTOR,
            "cruiseSpeed": cruise_speed_m_s,
            "hoverSpeed": cruise_speed_m_s,
            "globalPlanAltitudeMode": ALTITUDE_MODE_ABSOLUTE,
            "plannedHomePosition": [home.lat, home.lon, home.alt_amsl],
            "items": mission_items,
        },
        "geoFence": fence or {"circles": [], "polygons": [], "version": 2},
        "rallyPoints": {"points": [], "version": 2},
    }


def plan_with_fence(
    fence: dict[str, Any], home: GeoPoint, cruise_speed_m_s: float
) -> dict[str, Any]:
    """A ``.plan`` with a fence and no mission items (QGroundControl still wants a planned home)."""
    return _plan([], home, cruise_speed_m_s, fence)


def plan_from_points(
    points: Sequence[GeoPoint], *, cruise_speed_m_s: float, fence: dict[str, Any] | None = None
) -> dict[str, Any]:
    """A ``.plan`` document QGroundControl opens; ``points_from_plan`` reads it back to the same points."""
    if len(points) < 2:
        raise RouteError("a route needs at least 2 delivery points")
    start, first = points[0], points[1]
    climb_target = GeoPoint(lat=start.lat, lon=start.lon, alt_amsl=first.alt_amsl)
    # params 1-4: takeoff (pitch, -, -, yaw), waypoint (hold s, acceptance m, pass m, yaw),
    # land (abort alt, precision-land mode, -, yaw); None is QGC's NaN ("keep current yaw").
    items = [_item(NAV_TAKEOFF, climb_target, 1, [0, 0, 0, None])]
    for index, point in enumerate(points[1:-1], start=2):
        items.append(_item(NAV_WAYPOINT, point, index, [0, 0, 0, None]))
    items.append(_item(NAV_LAND, points[-1], len(points), [0, 0, 0, None]))
    return _plan(items, start, cruise_speed_m_s, fence)
