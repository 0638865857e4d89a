from __future__ import annotations

from datetime import datetime

from pydantic import Field

from skydrop_contracts.enums import ParcelStatus

from .common import (
    Address,
    ApiModel,
    Id,
    Name128,
    OptionalName128,
    OptionalPhone,
    OutModel,
    Phone,
    Text500,
)

Dimension = Field(default=None, gt=0, le=3, description="metres")


class ParcelCreate(ApiModel):
    description: Text500 = ""
    weight_kg: float = Field(gt=0, le=1000, description="kg; must also fit the vehicle's payload")
    length_m: float | None = Dimension
    width_m: float | None = Dimension
    height_m: float | None = Dimension
    sender_name: OptionalName128 = ""
    sender_phone: OptionalPhone = ""
    recipient_name: Name128
    recipient_phone: Phone
    recipient_address: Address
    priority: int = Field(default=0, ge=-100, le=100, description="dispatch takes higher first")
    destination_pad_id: Id | None = Field(
        default=None, description="the destination pad dispatch flies it to"
    )


class ParcelUpdate(ApiModel):
    """Only the fields given change; allowed until the parcel is in flight."""

    description: Text500 | None = None
    weight_kg: float | None = Field(default=None, gt=0, le=1000)
    length_m: float | None = Dimension
    width_m: float | None = Dimension
    height_m: float | None = Dimension
    sender_name: OptionalName128 | None = None
    sender_phone: OptionalPhone | None = None
    recipient_name: Name128 | None = None
    recipient_phone: Phone | None = None
    recipient_address: Address | None = None
    priority: int | None = Field(default=None, ge=-100, le=100)
    destination_pad_id: Id | None = None


class ParcelOut(OutModel):
    id: int
    tracking_code: str
    description: str
    weight_kg: float
    length_m: float | None
    width_m: float | None
    height_m: float | None
    sender_name: str
    sender_phone: str
    recipient_name: str
    recipient_phone: str
    recipient_address: str
    priority: int
    destination_pad_id: int | None
    status: ParcelStatus
    created_at: datetime
    updated_at: datetime
    status_changed_at: datetime
