"""Zone outlines: checking them, and drawing them in a route's local metric frame.

Geometry is done by shapely in PX4's local projection (metres east/north of a
reference point, ``skydrop_contracts.geo.LocalProjection``) so buffers and
distances are in metres; x is east, y is north.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import shapely
from pydantic import ValidationError
from shapely.geometry.base import BaseGeometry

from skydrop_contracts.geo import LocalProjection

from ..schemas.zones import ZoneIn

#: Segments per quarter circle when a circle becomes a polygon.
CIRCLE_QUAD_SEGS = 8


class ZoneError(ValueError):
    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message


def zone_in(fields: dict[str, Any], label: str) -> ZoneIn:
    """A zone read from a file; ZoneError names the item (``label``) and its first problem."""
    try:
        return ZoneIn.model_validate(fields)
    except ValidationError as exc:
        error = exc.errors()[0]
        where = ".".join(str(part) for part in error["loc"])
        raise ZoneError(f"{label}: {where + ': ' if where else ''}{error['msg']}") from None


def _ring(vertices: Sequence[dict[str, float]]) -> list[tuple[float, float]]:
    return [(v["lon"], v["lat"]) for v in vertices]


def check_geometry(geometry: dict[str, Any], max_vertices: int) -> None:
    """Refuse outlines no zone can have: too many corners, crossing edges, no area."""
    if geometry["type"] == "circle":
        if not geometry["radius_m"] > 0:
            raise ZoneError(f"a circle needs a radius above 0 m, got {geometry['radius_m']!r}")
        return
    ring = _ring(geometry["vertices"])
    if len(ring) > max_vertices:
        raise ZoneError(f"the polygon has {len(ring)} vertices; at most {max_vertices} are allowed")
    if len(set(ring)) < 3:
        raise ZoneError("a polygon needs at least 3 distinct vertices")
    polygon = shapely.Polygon(ring)
    if not polygon.is_valid:
        # e.g. "Self-intersection[127.3665 36.3832]": shapely names the point (lon lat).
        reason = shapely.is_valid_reason(polygon)
        raise ZoneError(f"the polygon is not a simple outline ({reason}); its edges must not cross")
    if polygon.area == 0:
        raise ZoneError("the polygon has no area: its vertices lie on one line")


def centre_of(geometry: dict[str, Any]) -> tuple[float, float]:
    """A representative (lat, lon) of an outline: a circle's centre, a polygon's first corner."""
    if geometry["type"] == "circle":
        return geometry["center"]["lat"], geometry["center"]["lon"]
    first = geometry["vertices"][0]
    return first["lat"], first["lon"]


def footprints(
    geometries: Sequence[dict[str, Any]],
    projection: LocalProjection,
    grow_m: float = 0.0,
    quad_segs: int = CIRCLE_QUAD_SEGS,
) -> list[BaseGeometry]:
    """Each outline as a shapely polygon in the projection's frame, grown by ``grow_m`` (may be < 0).

    A circle becomes a polygon around it with ``quad_segs`` segments per quarter. Built with
    shapely's array functions: a route is checked against a thousand zones in milliseconds.
    """
    polygon_at = [i for i, g in enumerate(geometries) if g["type"] == "polygon"]
    circle_at = [i for i, g in enumerate(geometries) if g["type"] == "circle"]
    rings = [_ring(geometries[i]["vertices"]) for i in polygon_at]
    corners = [corner for ring in rings for corner in ring]
    centres = [(geometries[i]["center"]["lon"], geometries[i]["center"]["lat"]) for i in circle_at]
    lon_lat = np.array(corners + centres, dtype=float).reshape(-1, 2)
    north, east = projection.project_arrays(lon_lat[:, 1], lon_lat[:, 0])
    xy = np.column_stack((east, north))
    shapes = np.empty(len(geometries), dtype=object)
    if rings:
        ring_of = np.repeat(np.arange(len(rings)), [len(ring) for ring in rings])
        outlines = shapely.polygons(shapely.linearrings(xy[: len(corners)], indices=ring_of))
        shapes[polygon_at] = (
            shapely.buffer(outlines, grow_m, join_style="mitre") if grow_m else outlines
        )
    if centres:
        # The polygon's edges lie inside the circle; this radius puts them outside it, so
        # the approximation never shrinks a keep-out circle.
        radii = np.array([geometries[i]["radius_m"] for i in circle_at]) + grow_m
        radii /= math.cos(math.pi / (4 * quad_segs))
        shapes[circle_at] = shapely.buffer(
            shapely.points(xy[len(corners) :]), radii, quad_segs=quad_segs
        )
    return list(shapes)
