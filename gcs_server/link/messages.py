"""Link messages the GCS builds (``assign_delivery``) and the words it uses when it refuses one."""

from __future__ import annotations

import json

from pydantic import ValidationError

from skydrop_contracts.link import AssignDelivery, FenceZone, LandingSettings, ParcelInfo

from ..models import Delivery


def assignment_of(delivery: Delivery, fence: list[FenceZone]) -> AssignDelivery:
    """The ``assign_delivery`` of a delivery loaded with its points and parcel, with the
    zones its vehicle carries as geofence (``airspace.fence``)."""
    parcel = delivery.parcel
    return AssignDelivery(
        fence=fence,
        delivery_id=delivery.id,
        points=delivery.route(),
        parcel=ParcelInfo(
            parcel_id=parcel.id, tracking_code=parcel.tracking_code, weight_kg=parcel.weight_kg
        ),
        landing=LandingSettings.model_validate(delivery.landing_settings),
    )


def frame_id(raw: str | bytes) -> str | None:
    """The ``id`` of a frame that failed validation, if it has a readable one (for ``error.ref_id``)."""
    try:
        found = json.loads(raw).get("id")
    except (ValueError, AttributeError):
        return None
    return found if isinstance(found, str) and 0 < len(found) <= 64 else None


def describe_error(exc: Exception) -> str:
    """One line naming the first thing wrong with a frame (and how many more there are)."""
    if isinstance(exc, ValidationError):
        first = exc.errors()[0]
        where = ".".join(str(part) for part in first["loc"]) or "message"
        more = f" (and {exc.error_count() - 1} more)" if exc.error_count() > 1 else ""
        return f"invalid message: {where}: {first['msg']}{more}"
    return f"invalid message: {exc}"
