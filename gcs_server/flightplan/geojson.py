"""GeoJSON (RFC 7946) routes and tracks. Positions are ``[lon, lat, alt AMSL m]``."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from skydrop_contracts.geo import GeoPoint

from ..schemas.deliveries import TrackPointOut
from .validation import RouteError, point_label, to_points


def route_feature_collection(
    points: Sequence[GeoPoint], properties: dict[str, Any]
) -> dict[str, Any]:
    """The route as one LineString plus one Point per delivery point (for labels on a map)."""
    count = len(points)
    line = {
        "type": "Feature",
        "geometry": {
            "type": "LineString",
            "coordinates": [[p.lon, p.lat, p.alt_amsl] for p in points],
        },
        "properties": {"kind": "route", "altitude": "AMSL", **properties},
    }
    markers = [
        {
            "type": "Feature",
            "geometry": {"type": "Point", "coordinates": [p.lon, p.lat, p.alt_amsl]},
            "properties": {
                "kind": "delivery_point",
                "index": i + 1,
                "label": point_label(i, count),
            },
        }
        for i, p in enumerate(points)
    ]
    return {"type": "FeatureCollection", "features": [line, *markers]}


_OTHER_GEOMETRIES = (
    "Point",
    "MultiPoint",
    "Polygon",
    "MultiPolygon",
    "MultiLineString",
    "GeometryCollection",
)


def _geometries(document: Any) -> list[Any]:
    """The geometries of a FeatureCollection, a Feature or a bare geometry (RFC 7946 does not nest them)."""
    if not isinstance(document, dict):
        raise RouteError("not a GeoJSON object")
    kind = document.get("type")
    if kind == "FeatureCollection":
        features = document.get("features")
        if not isinstance(features, list):
            raise RouteError('a FeatureCollection needs a "features" list')
        if not all(isinstance(f, dict) and f.get("type") == "Feature" for f in features):
            raise RouteError("every member of a FeatureCollection's features must be a Feature")
        return [feature.get("geometry") for feature in features]
    if kind == "Feature":
        return [document.get("geometry")]
    return [document]


def _line_strings(document: Any) -> list[Any]:
    lines = []
    for geometry in _geometries(document):
        if geometry is None:
            continue
        kind = geometry.get("type") if isinstance(geometry, dict) else None
        if kind == "LineString":
            lines.append(geometry.get("coordinates"))
        elif kind not in _OTHER_GEOMETRIES:
            raise RouteError(f"unknown GeoJSON type {kind!r}")
    return lines


def points_from_geojson(document: Any) -> list[GeoPoint]:
    """The delivery points of the one LineString in a GeoJSON document; altitudes must be AMSL."""
    lines = _line_strings(document)
    if len(lines) != 1:
        raise RouteError(f"expected exactly one LineString (the route), found {len(lines)}")
    coordinates = lines[0]
    if not isinstance(coordinates, list):
        raise RouteError("the LineString's coordinates must be a list")
    triples = []
    for index, position in enumerate(coordinates):
        if not isinstance(position, list) or len(position) != 3:
            raise RouteError(
                f"position {index + 1}: expected [longitude, latitude, altitude AMSL], got {position!r}"[
                    :300
                ],
                index,
            )
        lon, lat, alt = position
        triples.append((lat, lon, alt))
    return to_points(triples, where="position")


def track_feature_collection(
    track: Sequence[TrackPointOut], properties: dict[str, Any]
) -> dict[str, Any]:
    """The flown track; ``coordTimes`` holds each position's UTC time (the togeojson convention)."""
    if not track:
        return {"type": "FeatureCollection", "features": []}
    coordinates = [[p.lon, p.lat, p.alt_amsl] for p in track]
    geometry = (
        {"type": "Point", "coordinates": coordinates[0]}
        if len(coordinates) == 1
        else {"type": "LineString", "coordinates": coordinates}
    )
    feature = {
        "type": "Feature",
        "geometry": geometry,
        "properties": {
            "kind": "track",
            "altitude": "AMSL",
            "coordTimes": [p.ts.isoformat() for p in track],
            **properties,
        },
    }
    return {"type": "FeatureCollection", "features": [feature]}
