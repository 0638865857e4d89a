from __future__ import annotations

from pydantic import Field

from skydrop_contracts.geo import GeoPoint

from .common import ApiModel, Id


class RouteIn(ApiModel):
    points: list[GeoPoint] = Field(max_length=1000)
    vehicle_id: Id | None = Field(
        default=None, description="also check the round trip against this vehicle's battery"
    )


class RouteCheckOut(ApiModel):
    points: list[GeoPoint]
    length_m: float = Field(description="one way, horizontal")
    round_trip_time_s: float | None = Field(
        default=None, description="with the vehicle given; out and back with both landings"
    )
    usable_flight_time_s: float | None = Field(
        default=None, description="the vehicle's flight time after its battery reserve"
    )
