"""The ``geoFence`` section of a QGroundControl ``.plan`` file, to and from zones.

QGroundControl's fence (``GeoFenceController``, version 2)::

    "geoFence": {
        "version": 2,
        "polygons": [{"version": 1, "inclusion": true, "polygon": [[lat, lon], …]}],
        "circles": [{"version": 1, "inclusion": false,
                     "circle": {"center": [lat, lon], "radius": metres}}],
        "breachReturn": [lat, lon, alt]          (optional; not a zone, ignored)
    }

An inclusion item is a keep-in area, an exclusion item a keep-out zone. A
fence has no heights: imported items span the altitude range the GCS accepts
(``alt_amsl_min_m`` … ``alt_amsl_max_m``), and export writes keep-in and
keep-out zones only (obstacles have heights and are flown over).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from ..models.zone import Zone, ZoneKind
from ..schemas.zones import ZoneIn
from .shapes import ZoneError, zone_in

FENCE_VERSION = 2
ITEM_VERSION = 1
_FENCE_KEYS = {"version", "polygons", "circles", "breachReturn"}
_POLYGON_KEYS = {"version", "inclusion", "polygon"}
_CIRCLE_KEYS = {"version", "inclusion", "circle"}


def _number(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ZoneError(f"{what} must be a finite number, got {value!r}")
    return float(value)


def _lat_lon(value: Any, what: str) -> dict[str, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise ZoneError(f"{what} must be [lat, lon], got {value!r}")
    return {
        "lat": _number(value[0], f"{what} latitude"),
        "lon": _number(value[1], f"{what} longitude"),
    }


def _keys(item: Any, allowed: set[str], label: str) -> dict[str, Any]:
    if not isinstance(item, dict):
        raise ZoneError(f"{label}: not an object")
    unknown = sorted(set(item) - allowed)
    if unknown:
        raise ZoneError(
            f"{label}: unknown field {unknown[0]!r}; QGroundControl writes {sorted(allowed)}"
        )
    if not isinstance(item.get("inclusion"), bool):
        raise ZoneError(f'{label}: "inclusion" must be true or false')
    return item


def zones_from_plan(
    plan: Any, floor_amsl_m: float, ceiling_amsl_m: float
) -> list[tuple[str, ZoneIn]]:
    """The fence's items as (label, zone); an absent fence is none. ZoneError names the bad item."""
    if not isinstance(plan, dict) or plan.get("fileType") != "Plan":
        raise ZoneError('not a QGroundControl plan: expected a JSON object with "fileType": "Plan"')
    fence = plan.get("geoFence")
    if fence is None:
        return []
    if not isinstance(fence, dict):
        raise ZoneError("geoFence: not an object")
    unknown = sorted(set(fence) - _FENCE_KEYS)
    if unknown:
        raise ZoneError(f"geoFence: unknown item {unknown[0]!r}; a fence has polygons and circles")
    band = {"floor_amsl_m": floor_amsl_m, "ceiling_amsl_m": ceiling_amsl_m}
    found: list[tuple[str, ZoneIn]] = []
    for number, item in enumerate(_list(fence, "polygons"), start=1):
        label = f"fence polygon {number}"
        item = _keys(item, _POLYGON_KEYS, label)
        corners = item.get("polygon")
        if not isinstance(corners, list):
            raise ZoneError(f'{label}: "polygon" must be a list of [lat, lon]')
        vertices = [_lat_lon(c, f"{label} vertex {i}") for i, c in enumerate(corners, start=1)]
        polygon = {"type": "polygon", "vertices": vertices}
        found.append((label, zone_in({**band, **_kind(item, label), "geometry": polygon}, label)))
    for number, item in enumerate(_list(fence, "circles"), start=1):
        label = f"fence circle {number}"
        item = _keys(item, _CIRCLE_KEYS, label)
        circle = item.get("circle")
        if not isinstance(circle, dict) or set(circle) != {"center", "radius"}:
            raise ZoneError(f'{label}: "circle" must be {{"center": [lat, lon], "radius": m}}')
        radius = _number(circle["radius"], f"{label} radius")
        if radius <= 0:
            raise ZoneError(f"{label}: the radius must be above 0 m, got {radius:g}")
        circle_geometry: dict[str, Any] = {
            "type": "circle",
            "center": _lat_lon(circle["center"], f"{label} centre"),
            "radius_m": radius,
        }
        found.append(
            (label, zone_in({**band, **_kind(item, label), "geometry": circle_geometry}, label))
        )
    return found


def _list(fence: dict[str, Any], key: str) -> list[Any]:
    items = fence.get(key, [])
    if not isinstance(items, list):
        raise ZoneError(f"geoFence.{key}: not a list")
    return items


def _kind(item: dict[str, Any], label: str) -> dict[str, Any]:
    inclusion = item["inclusion"]
    return {
        "kind": ZoneKind.KEEP_IN if inclusion else ZoneKind.KEEP_OUT,
        "name": f"{'inclusion' if inclusion else 'exclusion'} {label.removeprefix('fence ')}",
        "reason": "imported from a QGroundControl plan",
    }


def fence_from_zones(zones: Sequence[Zone]) -> dict[str, Any]:
    """A ``geoFence`` section of the keep-in and keep-out zones; ``zones_from_plan`` reads it back."""
    polygons, circles = [], []
    for zone in zones:
        if zone.kind is ZoneKind.OBSTACLE:
            continue
        inclusion = zone.kind is ZoneKind.KEEP_IN
        geometry = zone.geometry
        if geometry["type"] == "polygon":
            polygon = [[v["lat"], v["lon"]] for v in geometry["vertices"]]
            polygons.append({"version": ITEM_VERSION, "inclusion": inclusion, "polygon": polygon})
        else:
            centre = [geometry["center"]["lat"], geometry["center"]["lon"]]
            circle = {"center": centre, "radius": geometry["radius_m"]}
            circles.append({"version": ITEM_VERSION, "inclusion": inclusion, "circle": circle})
    return {"version": FENCE_VERSION, "polygons": polygons, "circles": circles}
