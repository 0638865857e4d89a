"""The tactical separation check's records: an event on both deliveries, a hold for the one that gives way.

A loss of separation is stored as a ``separation`` event (``body.lost`` true) on
each of the two deliveries, with the other vehicle, the distances and the
minima; the delivery that gives way (``airspace.separation.yielding``) is told
to hold by the system, with the reason in the audit log. Its regaining is a
``separation`` event with ``body.lost`` false on both. These events come from
the GCS, not from an agent: their ``seq`` is 0 and they move no delivery on.
"""

from __future__ import annotations

from collections.abc import Sequence
from datetime import datetime

import structlog
from sqlalchemy.ext.asyncio import AsyncSession

from skydrop_contracts.enums import CommandAction, EventKind

from ..airspace.separation import Change, Fix, Minima, Rank, Spacing
from ..models import CommandRecord, Delivery, DeliveryEvent
from . import agent_commands, commands
from .agent_events import own_delivery
from .audit import SYSTEM
from .dispatch import CommandDispatcher

log = structlog.get_logger(__name__)


def rank_of(delivery: Delivery) -> Rank:
    return Rank(delivery.id, delivery.parcel.priority, delivery.started_at)


async def deliveries_of(session: AsyncSession, change: Change) -> tuple[Delivery, Delivery] | None:
    """The two deliveries of the change, if each is flown by the vehicle that reported it."""
    first = await own_delivery(session, change.first.vehicle_id, change.first.delivery_id)
    second = await own_delivery(session, change.second.vehicle_id, change.second.delivery_id)
    if first is None or second is None:
        return None
    return first, second


def _apart(s: Spacing) -> str:
    """How far the other vehicle is, e.g. "18 m away, 4 m above"."""
    height = abs(s.vertical_m)
    where = (
        "level" if height < 0.5 else f"{height:.0f} m {'above' if s.vertical_m > 0 else 'below'}"
    )
    return f"{s.horizontal_m:.0f} m away, {where}"


def _event(
    fix: Fix, delivery: Delivery, message: str, body: dict[str, object], at: datetime
) -> DeliveryEvent:
    return DeliveryEvent.of_gcs(
        fix.vehicle_id, delivery.id, EventKind.SEPARATION, fix.state, message, body, at
    )


def _sides(
    change: Change, first: Delivery, second: Delivery
) -> list[tuple[Fix, Delivery, Delivery, Spacing | None]]:
    """Each vehicle's view: its fix, its delivery, the other's delivery, the other's offset."""
    s = change.spacing
    flipped = None if s is None else Spacing(s.horizontal_m, -s.vertical_m)
    return [(change.first, first, second, s), (change.second, second, first, flipped)]


async def record_loss(
    session: AsyncSession,
    change: Change,
    first: Delivery,
    second: Delivery,
    gives_way: Delivery,
    minima: Minima,
    at: datetime,
) -> list[DeliveryEvent]:
    """Store the loss of separation on both deliveries (committed); the rows, first vehicle's first."""
    assert change.spacing is not None
    rows = []
    for fix, own, other, offset in _sides(change, first, second):
        assert offset is not None
        who = "this vehicle" if own is gives_way else repr(gives_way.vehicle.name)
        message = (
            f"separation lost: {other.vehicle.name!r} is {_apart(offset)} (minima "
            f"{minima.horizontal_m:.0f} m sideways, {minima.vertical_m:.0f} m in height); "
            f"{who} gives way and holds"
        )
        body: dict[str, object] = {
            "lost": True,
            "other_vehicle_id": other.vehicle_id,
            "other_delivery_id": other.id,
            "horizontal_m": round(offset.horizontal_m, 1),
            "vertical_m": round(offset.vertical_m, 1),
            "minimum_horizontal_m": minima.horizontal_m,
            "minimum_vertical_m": minima.vertical_m,
            "gives_way_delivery_id": gives_way.id,
        }
        rows.append(_event(fix, own, message, body, at))
    session.add_all(rows)
    await session.commit()
    return rows


async def record_regained(
    session: AsyncSession, change: Change, first: Delivery, second: Delivery, at: datetime
) -> list[DeliveryEvent]:
    """Store on both deliveries that separation is back (committed); the rows."""
    rows = []
    for fix, own, other, offset in _sides(change, first, second):
        if offset is not None:
            message = f"separation regained: {other.vehicle.name!r} is {_apart(offset)}"
        elif change.left_vehicle_id == fix.vehicle_id:
            message = f"separation regained: this vehicle is {change.why}"
        else:
            message = f"separation regained: {other.vehicle.name!r} is {change.why}"
        body: dict[str, object] = {
            "lost": False,
            "other_vehicle_id": other.vehicle_id,
            "other_delivery_id": other.id,
            "horizontal_m": None if offset is None else round(offset.horizontal_m, 1),
            "vertical_m": None if offset is None else round(offset.vertical_m, 1),
        }
        if offset is None:
            body["why"] = change.why
        rows.append(_event(fix, own, message, body, at))
    session.add_all(rows)
    await session.commit()
    return rows


async def hold(
    session: AsyncSession, dispatcher: CommandDispatcher, delivery: Delivery, other: Delivery
) -> CommandRecord | None:
    """Tell the delivery that gives way to hold, as the system; None when it holds already
    (or a hold is on its way) or its state allows no hold."""
    pending: Sequence[CommandRecord] = await agent_commands.pending_commands(
        session, [delivery.vehicle_id]
    )
    if any(c.delivery_id == delivery.id and c.action is CommandAction.HOLD for c in pending):
        return None
    refused = commands.refusal(CommandAction.HOLD, delivery)
    if refused is not None:
        log.info("separation_hold_skipped", delivery_id=delivery.id, reason=refused)
        return None
    return await commands.issue_command(
        session,
        dispatcher,
        SYSTEM,
        delivery.id,
        CommandAction.HOLD,
        reason=(
            f"separation lost with {other.vehicle.name!r} (delivery {other.id}); "
            "this delivery gives way"
        ),
    )
