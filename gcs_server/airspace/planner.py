"""Routes around zones: the shortest path at one cruise height on a visibility graph.

At the cruise height, every keep-out zone and obstacle whose band (floor to
ceiling, widened by the vertical buffer) holds that height blocks its outline
grown by the horizontal buffer. The graph's nodes are the start, the
destination and the corners of the outlines grown a little more (so a path
along them never touches a blocked area); an edge joins two nodes whose
straight segment meets no blocked area and stays inside the keep-in areas
shrunk by the buffer. networkx finds the shortest path. The route climbs
straight up from dp_1 to the cruise height, follows the path and descends
straight down onto dp_n.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import networkx as nx
import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from skydrop_contracts.geo import GeoPoint, LocalProjection

from ..models.zone import Zone, ZoneKind
from .check import Buffers
from .shapes import footprints

#: How much further out than the buffer the path's corners lie, metres.
CORNER_MARGIN_M = 1.0
#: Circles are drawn as octagons for the graph: 8 corners rather than 32 per circle.
GRAPH_QUAD_SEGS = 2


class PlanError(ValueError):
    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message


def _corners(shapes: Sequence[BaseGeometry]) -> list[tuple[float, float]]:
    corners: list[tuple[float, float]] = []
    for shape in shapes:
        for polygon in getattr(shape, "geoms", [shape]):
            if not polygon.is_empty:
                corners.extend(tuple(c) for c in np.asarray(polygon.exterior.coords)[:-1])
    return corners


def _keep_in_area(
    keep_in: Sequence[Zone], cruise: float, buffers: Buffers, projection: LocalProjection
) -> tuple[BaseGeometry | None, list[tuple[float, float]]]:
    """Where the path may go when keep-in areas exist (None: anywhere), and its corners."""
    if not keep_in:
        return None, []
    usable = [
        z for z in keep_in if z.floor_amsl_m <= cruise <= z.ceiling_amsl_m - buffers.vertical_m
    ]
    if not usable:
        raise PlanError(
            f"no keep-in area allows {cruise:.0f} m AMSL with the {buffers.vertical_m:g} m "
            "vertical buffer below its ceiling; choose a lower cruise height"
        )
    geometries = [z.geometry for z in usable]
    area = shapely.union_all(footprints(geometries, projection, -buffers.horizontal_m))
    inner = footprints(
        geometries, projection, -(buffers.horizontal_m + CORNER_MARGIN_M), GRAPH_QUAD_SEGS
    )
    return area, _corners(inner)


def plan_route(
    zones: Sequence[Zone],
    start: GeoPoint,
    destination: GeoPoint,
    cruise_alt_amsl_m: float,
    buffers: Buffers,
) -> list[GeoPoint]:
    """dp_1, the climb, the shortest clear path at the cruise height, the descent, dp_n."""
    cruise = cruise_alt_amsl_m
    if cruise < max(start.alt_amsl, destination.alt_amsl):
        raise PlanError(
            f"the cruise height {cruise:.0f} m AMSL is below the start or the destination"
        )
    projection = LocalProjection.at(start)
    blocking = [
        z
        for z in zones
        if z.kind is not ZoneKind.KEEP_IN
        and z.floor_amsl_m - buffers.vertical_m <= cruise <= z.ceiling_amsl_m + buffers.vertical_m
    ]
    geometries = [z.geometry for z in blocking]
    blocked = footprints(geometries, projection, buffers.horizontal_m)
    area, inner_corners = _keep_in_area(
        [z for z in zones if z.kind is ZoneKind.KEEP_IN], cruise, buffers, projection
    )
    ends = [projection.project(p.lat, p.lon)[::-1] for p in (start, destination)]  # (east, north)
    for label, end in zip(("start", "destination"), ends, strict=True):
        here = shapely.Point(end)
        for zone, shape in zip(blocking, blocked, strict=True):
            if shape.covers(here):
                raise PlanError(
                    f"the {label} is within {buffers.horizontal_m:g} m of {zone.kind.value} "
                    f"{zone.name!r} (zone {zone.id}), which reaches {zone.ceiling_amsl_m:.0f} m "
                    f"AMSL: fly above {zone.ceiling_amsl_m + buffers.vertical_m:.0f} m or move the {label}"
                )
        if area is not None and not area.covers(here):
            raise PlanError(f"the {label} is not {buffers.horizontal_m:g} m inside a keep-in area")
    outer = footprints(
        geometries, projection, buffers.horizontal_m + CORNER_MARGIN_M, GRAPH_QUAD_SEGS
    )
    tree = shapely.STRtree(blocked)
    nodes = [*ends, *_corners(outer), *inner_corners]
    # Corners inside another blocked area (or outside the keep-in area) are no way round.
    inside = set(tree.query(shapely.points(nodes), predicate="intersects")[0].tolist())
    usable = [
        node
        for index, node in enumerate(nodes)
        if index < 2 or (index not in inside and (area is None or area.covers(shapely.Point(node))))
    ]
    pairs = list(itertools.combinations(range(len(usable)), 2))
    segments = shapely.linestrings([[usable[i], usable[j]] for i, j in pairs])
    hit = set(tree.query(segments, predicate="intersects")[0].tolist())
    graph = nx.Graph()
    for index, (i, j) in enumerate(pairs):
        if index in hit or (area is not None and not area.covers(segments[index])):
            continue
        graph.add_edge(i, j, weight=float(segments[index].length))
    try:
        path = nx.shortest_path(graph, 0, 1, weight="weight")
    except (nx.NetworkXNoPath, nx.NodeNotFound):
        raise PlanError(
            f"no path at {cruise:.0f} m AMSL keeps {buffers.horizontal_m:g} m clear of the "
            "zones and obstacles between the start and the destination; try another cruise height"
        ) from None
    waypoints = [projection.reproject(usable[i][1], usable[i][0]) for i in path[1:-1]]
    waypoints = [(start.lat, start.lon), *waypoints, (destination.lat, destination.lon)]
    route = [start, *(GeoPoint(lat=lat, lon=lon, alt_amsl=cruise) for lat, lon in waypoints)]
    route.append(destination)
    # A pad at the cruise height needs no climb (or descent) point above it.
    return [p for i, p in enumerate(route) if i == 0 or p != route[i - 1]]
