"""Zones and obstacles as GeoJSON (RFC 7946): one Feature per zone.

A Polygon (its outer ring; holes are refused) or a Point with a ``radius_m``
property (a circle). Properties: ``name``, ``kind`` (``keep_out``,
``keep_in``, ``obstacle``), ``reason``, ``floor_amsl_m``, ``ceiling_amsl_m``,
``active_from``, ``active_until``. A building or mast can instead give its
``height_m`` (or ``height``, as OpenStreetMap does) above ``ground_amsl_m``;
a feature with a height and no kind is an obstacle. Without floor and ceiling a
zone spans the altitude range the GCS accepts.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from ..models.zone import Zone, ZoneKind
from ..schemas.zones import ZoneIn, ZoneOut
from .shapes import ZoneError, zone_in

_ZONE_FIELDS = (
    "name",
    "kind",
    "reason",
    "floor_amsl_m",
    "ceiling_amsl_m",
    "active_from",
    "active_until",
)
#: ``id`` is what export writes; import ignores it (a file's zones are stored as new ones).
_PROPERTIES = {"id", *_ZONE_FIELDS, "radius_m", "height_m", "height", "ground_amsl_m"}


def _features(document: Any) -> list[Any]:
    if isinstance(document, dict) and document.get("type") == "FeatureCollection":
        features = document.get("features")
        if not isinstance(features, list):
            raise ZoneError('the FeatureCollection has no "features" list')
        return features
    if isinstance(document, dict) and document.get("type") == "Feature":
        return [document]
    raise ZoneError("expected a GeoJSON FeatureCollection or Feature")


def _geometry(geometry: Any, properties: dict[str, Any], label: str) -> dict[str, Any]:
    if not isinstance(geometry, dict):
        raise ZoneError(f"{label}: no geometry")
    kind, coords = geometry.get("type"), geometry.get("coordinates")
    if not isinstance(coords, list):
        raise ZoneError(f"{label}: {kind} without a coordinates list")
    try:
        if kind == "Polygon":
            if len(coords) != 1:
                raise ZoneError(f"{label}: a zone polygon has one ring; holes are not supported")
            return {"type": "polygon", "vertices": [{"lon": c[0], "lat": c[1]} for c in coords[0]]}
        if kind == "Point":
            if "radius_m" not in properties:
                raise ZoneError(f"{label}: a Point zone needs a radius_m property (a circle)")
            centre = {"lon": coords[0], "lat": coords[1]}
            return {"type": "circle", "center": centre, "radius_m": properties["radius_m"]}
    except (TypeError, IndexError, KeyError):
        raise ZoneError(f"{label}: malformed {kind} coordinates") from None
    raise ZoneError(
        f"{label}: geometry {kind!r} is not a zone; use Polygon, or Point with radius_m"
    )


def _band(properties: dict[str, Any], label: str, floor: float, ceiling: float) -> dict[str, Any]:
    height = properties.get("height_m", properties.get("height"))
    if height is None:
        return {
            "floor_amsl_m": properties.get("floor_amsl_m", floor),
            "ceiling_amsl_m": properties.get("ceiling_amsl_m", ceiling),
        }
    ground = properties.get("ground_amsl_m", properties.get("floor_amsl_m"))
    if not isinstance(ground, int | float) or not isinstance(height, int | float):
        raise ZoneError(
            f"{label}: a height needs a numeric ground_amsl_m (the ground under it, AMSL)"
        )
    return {"floor_amsl_m": ground, "ceiling_amsl_m": ground + height}


def zones_from_geojson(
    document: Any, floor_amsl_m: float, ceiling_amsl_m: float
) -> list[tuple[str, ZoneIn]]:
    """Each feature as (label, zone); ZoneError names the feature at fault."""
    found: list[tuple[str, ZoneIn]] = []
    for number, feature in enumerate(_features(document), start=1):
        label = f"feature {number}"
        if not isinstance(feature, dict) or feature.get("type") != "Feature":
            raise ZoneError(f"{label}: not a GeoJSON Feature")
        properties = feature.get("properties") or {}
        if not isinstance(properties, dict):
            raise ZoneError(f"{label}: properties must be an object")
        unknown = sorted(set(properties) - _PROPERTIES)
        if unknown:
            raise ZoneError(f"{label}: unknown property {unknown[0]!r}")
        has_height = "height_m" in properties or "height" in properties
        fields = {
            "name": properties.get("name", label),
            "kind": properties.get("kind", ZoneKind.OBSTACLE if has_height else ZoneKind.KEEP_OUT),
            "reason": properties.get("reason", ""),
            "active_from": properties.get("active_from"),
            "active_until": properties.get("active_until"),
            "geometry": _geometry(feature.get("geometry"), properties, label),
            **_band(properties, label, floor_amsl_m, ceiling_amsl_m),
        }
        found.append((label, zone_in(fields, label)))
    return found


def feature_collection(zones: Sequence[Zone]) -> dict[str, Any]:
    """The zones as GeoJSON; ``zones_from_geojson`` reads it back to the same zones."""
    features = []
    for zone in zones:
        out = ZoneOut.model_validate(zone).model_dump(mode="json")
        geometry = out.pop("geometry")
        properties = {k: out[k] for k in _ZONE_FIELDS}
        properties["id"] = zone.id
        if geometry["type"] == "polygon":
            ring = [[v["lon"], v["lat"]] for v in geometry["vertices"]]
            shape = {"type": "Polygon", "coordinates": [[*ring, ring[0]]]}
        else:
            shape = {
                "type": "Point",
                "coordinates": [geometry["center"]["lon"], geometry["center"]["lat"]],
            }
            properties["radius_m"] = geometry["radius_m"]
        features.append({"type": "Feature", "geometry": shape, "properties": properties})
    return {"type": "FeatureCollection", "features": features}
