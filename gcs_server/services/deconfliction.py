"""Strategic deconfliction at start: the delivery's 4-D volume against every active delivery's."""

from __future__ import annotations

from datetime import datetime, timedelta

from sqlalchemy import select
from sqlalchemy.ext.asyncio import AsyncSession

from ..airspace.check import schedule
from ..airspace.deconfliction import Flight, Margins, first_meeting
from ..config import Settings
from ..errors import Conflict
from ..flightplan.validation import leg_times_s
from ..models import Delivery
from .deliveries import UNDER_WAY, envelope_of

#: How far ahead, and in what steps, the earliest start without a conflict is looked for.
_SEARCH_HORIZON = timedelta(hours=3)
_SEARCH_STEP = timedelta(seconds=5)


def margins_of(settings: Settings) -> Margins:
    return Margins(
        horizontal_m=settings.deconfliction_horizontal_m,
        vertical_m=settings.deconfliction_vertical_m,
        time_s=settings.deconfliction_time_margin_s,
    )


def flight_of(delivery: Delivery, settings: Settings, departure: datetime) -> Flight:
    envelope = envelope_of(delivery.vehicle, settings)
    points = delivery.route()
    windows = schedule(departure, leg_times_s(points, envelope), envelope.landing_allowance_s)
    return Flight(delivery.id, points, windows)


async def check_start(
    session: AsyncSession,
    settings: Settings,
    delivery: Delivery,
    departure: datetime,
    *,
    earliest: bool = False,
) -> None:
    """A 409 naming the other delivery, where and when, if this one started now would meet it."""
    active = (
        await session.scalars(
            select(Delivery).where(
                Delivery.status.in_(UNDER_WAY),
                Delivery.id != delivery.id,
                Delivery.started_at.is_not(None),
            )
        )
    ).all()
    others = [flight_of(d, settings, d.started_at) for d in active if d.started_at is not None]
    margins = margins_of(settings)
    meeting = first_meeting(flight_of(delivery, settings, departure), others, margins)
    if meeting is None:
        return
    detail: dict[str, object] = {
        "other_delivery_id": meeting.other_id,
        "lat": round(meeting.lat, 7),
        "lon": round(meeting.lon, 7),
        "alt_amsl": round(meeting.alt_amsl, 1),
        "at": meeting.at.isoformat(),
    }
    message = (
        f"delivery {delivery.id} would meet delivery {meeting.other_id} near "
        f"{meeting.lat:.5f}, {meeting.lon:.5f} at {meeting.alt_amsl:.0f} m AMSL around "
        f"{meeting.at:%H:%M:%S} UTC"
    )
    if earliest:
        later = departure + _SEARCH_STEP
        while later <= departure + _SEARCH_HORIZON:
            if first_meeting(flight_of(delivery, settings, later), others, margins) is None:
                detail["earliest_start_at"] = later.isoformat()
                message += f"; the earliest start without a conflict is {later:%H:%M:%S} UTC"
                break
            later += _SEARCH_STEP
        else:
            message += f"; no start within {_SEARCH_HORIZON} is free of conflicts"
    raise Conflict(message, **detail)
