"""Zones and known obstacles at the API edge; geometry in WGS-84 degrees, heights AMSL."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Literal

from pydantic import AwareDatetime, Field, model_validator

from skydrop_contracts.geo import GeoPoint

from ..models.zone import ZoneKind
from .common import ApiModel, Id, Name128, OutModel, Text500
from .routes import RouteCheckOut

#: The hard cap on polygon vertices; the configured limit (``zone_max_vertices``) is at most this.
MAX_VERTICES = 10_000


class LatLon(ApiModel):
    lat: float = Field(ge=-90.0, le=90.0, description="latitude, degrees (WGS-84)")
    lon: float = Field(ge=-180.0, le=180.0, description="longitude, degrees (WGS-84)")


class PolygonGeometry(ApiModel):
    type: Literal["polygon"] = "polygon"
    vertices: list[LatLon] = Field(
        min_length=3,
        max_length=MAX_VERTICES,
        description="the outline's corners in order (closing the ring is optional); edges must not cross",
    )

    @model_validator(mode="after")
    def _open_ring(self) -> PolygonGeometry:
        # Stored open, so that a ring closed by one file and not by another is the same zone.
        if len(self.vertices) > 3 and self.vertices[0] == self.vertices[-1]:
            self.vertices = self.vertices[:-1]
        return self


class CircleGeometry(ApiModel):
    type: Literal["circle"] = "circle"
    center: LatLon
    radius_m: float = Field(gt=0.0, le=100_000.0, description="metres")


ZoneGeometry = Annotated[PolygonGeometry | CircleGeometry, Field(discriminator="type")]
Altitude = Field(ge=-500.0, le=20_000.0, description="metres above mean sea level")


class ZoneIn(ApiModel):
    """A zone or an obstacle; ``PUT`` replaces every field."""

    name: Name128
    reason: Text500 = ""
    kind: ZoneKind = ZoneKind.KEEP_OUT
    geometry: ZoneGeometry
    floor_amsl_m: float = Altitude
    ceiling_amsl_m: float = Altitude
    active_from: AwareDatetime | None = Field(
        default=None, description="active from (ISO 8601 with zone); none: always was"
    )
    active_until: AwareDatetime | None = Field(
        default=None, description="active until (ISO 8601 with zone); none: for good"
    )

    @model_validator(mode="after")
    def _ordered(self) -> ZoneIn:
        if self.floor_amsl_m >= self.ceiling_amsl_m:
            raise ValueError(
                f"floor_amsl_m ({self.floor_amsl_m:g} m) must be below ceiling_amsl_m "
                f"({self.ceiling_amsl_m:g} m)"
            )
        if (
            self.active_from is not None
            and self.active_until is not None
            and self.active_from >= self.active_until
        ):
            raise ValueError("active_from must be before active_until")
        return self


class ZoneOut(OutModel):
    id: int
    name: str
    reason: str
    kind: ZoneKind
    geometry: ZoneGeometry
    floor_amsl_m: float
    ceiling_amsl_m: float
    active_from: datetime | None
    active_until: datetime | None
    created_at: datetime
    updated_at: datetime


class ZoneImportOut(ApiModel):
    zones: list[ZoneOut] = Field(description="the zones stored from the file")
    route: RouteCheckOut | None = Field(
        default=None, description="a .plan's mission as delivery points, when it has one"
    )


class RoutePlanIn(ApiModel):
    start: GeoPoint = Field(description="dp_1, the start pad")
    destination: GeoPoint = Field(description="dp_n, the drop point")
    cruise_alt_amsl_m: float = Field(
        ge=-500.0, le=9000.0, description="the height the route flies at between the pads"
    )
    vehicle_id: Id | None = Field(
        default=None, description="time the flight (and check the battery) for this vehicle"
    )
    departure: AwareDatetime | None = Field(
        default=None, description="when the flight leaves (zones active then count); none: now"
    )
