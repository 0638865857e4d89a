"""Destination pads and dispatch: request and response shapes."""

from __future__ import annotations

from datetime import datetime

from pydantic import Field

from skydrop_contracts.geo import GeoPoint

from .common import ApiModel, Id, Name128, OutModel
from .parcels import ParcelOut


class PadCreate(ApiModel):
    name: Name128
    position: GeoPoint = Field(description="where the vehicle lands: dp_n of dispatch routes")
    has_marker: bool = Field(
        default=True, description="an H marker is there: land by vision, else by position"
    )


class PadOut(OutModel):
    id: int
    name: str
    position: GeoPoint
    has_marker: bool
    created_at: datetime


class QueuedParcelOut(ApiModel):
    parcel: ParcelOut
    pad: PadOut


class AssignmentOut(ApiModel):
    parcel_id: int
    tracking_code: str
    vehicle_id: int
    vehicle_name: str
    pad_id: int
    points: list[GeoPoint] = Field(description="dp_1 (home pad) … dp_n (destination pad)")
    distance_m: float = Field(description="home pad to destination pad, horizontal")
    round_trip_s: float = Field(description="estimated, out and back with both landings")
    usable_s: float = Field(description="the vehicle's flight time with the reserve kept")
    why: str


class UnplacedOut(ApiModel):
    parcel_id: int
    tracking_code: str
    why: str


class PlanOut(ApiModel):
    assignments: list[AssignmentOut]
    unplaced: list[UnplacedOut]


class PlanRequest(ApiModel):
    parcel_ids: list[Id] | None = Field(
        default=None, max_length=10000, description="plan only these queued parcels; all if omitted"
    )


class AssignmentIn(ApiModel):
    parcel_id: Id
    vehicle_id: Id


class ApplyRequest(ApiModel):
    assignments: list[AssignmentIn] = Field(min_length=1, max_length=1000)


class ApplyOut(ApiModel):
    delivery_ids: list[int] = Field(description="the planned deliveries, in the order asked")
