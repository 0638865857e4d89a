"""Operator commands: check the delivery's state allows it, record it PENDING, hand it to the dispatcher.

The command's result comes later from the agent (or a timeout), through the
dispatcher's side; nothing here marks a command as carried out.
"""

from __future__ import annotations

import structlog
from sqlalchemy.ext.asyncio import AsyncSession

from skydrop_contracts.enums import AgentState, CommandAction, DeliveryStatus

from ..config import Settings
from ..errors import Conflict
from ..models import CommandRecord, Delivery, OpsStatus, utc_now
from . import airspace, audit, deconfliction, fleet
from .audit import SYSTEM, Actor
from .deliveries import (
    UNDER_WAY,
    active_delivery_of,
    check_route_for,
    envelope_of,
    get_delivery,
)
from .dispatch import CommandDispatcher
from .state import transition

log = structlog.get_logger(__name__)

_AIRBORNE_HINT = "needs a delivery under way (starting, in_flight or returning)"


def refusal(action: CommandAction, delivery: Delivery) -> str | None:
    """Why the delivery's state does not allow the command, or None if it does."""
    status, agent = delivery.status, delivery.agent_state
    if action is CommandAction.START:
        if status is not DeliveryStatus.PLANNED:
            return (
                f"delivery {delivery.id} is {status.value}; only a planned delivery can be started"
            )
        return None
    if status not in UNDER_WAY:
        return f"delivery {delivery.id} is {status.value}; {action.value} {_AIRBORNE_HINT}"
    if action is CommandAction.HOLD and agent is AgentState.HOLD:
        return f"delivery {delivery.id} is already holding"
    if action is CommandAction.RESUME and agent is not None and agent is not AgentState.HOLD:
        return f"delivery {delivery.id} is not holding (the agent reports {agent.value}); nothing to resume"
    if action is CommandAction.RETURN_HOME and status is DeliveryStatus.RETURNING:
        return f"delivery {delivery.id} is already returning home"
    return None


async def _record_and_dispatch(
    session: AsyncSession,
    dispatcher: CommandDispatcher,
    actor: Actor,
    delivery: Delivery,
    action: CommandAction,
    reason: str | None = None,
) -> CommandRecord:
    command = CommandRecord(
        delivery_id=delivery.id,
        vehicle_id=delivery.vehicle_id,
        action=action,
        issued_by_id=actor.user_id,
    )
    session.add(command)
    await session.flush()
    why = {} if reason is None else {"reason": reason}
    audit.record(
        session,
        actor,
        "delivery.command",
        "delivery",
        delivery.id,
        action=action.value,
        command_id=str(command.command_id),
        **why,
    )
    await session.commit()
    try:
        await dispatcher.dispatch(command, delivery)
    except Exception:
        # The command is stored as pending; the link's timeout will close it. An
        # operator must still see it rather than an error page.
        log.exception("command.dispatch_failed", command_id=str(command.command_id))
    return command


async def issue_command(
    session: AsyncSession,
    dispatcher: CommandDispatcher,
    actor: Actor,
    delivery_id: int,
    action: CommandAction,
    *,
    reason: str | None = None,
) -> CommandRecord:
    """``reason``: why the command was given, in its audit entry (a command of the system)."""
    if action is CommandAction.START:
        raise Conflict("start a delivery with POST /api/deliveries/{id}/start")
    delivery = await get_delivery(session, delivery_id)
    refused = refusal(action, delivery)
    if refused is not None:
        raise Conflict(refused)
    return await _record_and_dispatch(session, dispatcher, actor, delivery, action, reason)


async def start_delivery(
    session: AsyncSession,
    settings: Settings,
    dispatcher: CommandDispatcher,
    actor: Actor,
    delivery_id: int,
    *,
    earliest: bool = False,
) -> tuple[Delivery, CommandRecord]:
    """Move a planned delivery to ``starting`` and record the ``start`` command for its vehicle.

    ``earliest``: when its 4-D volume meets an active delivery's, the 409 also gives the
    earliest start without a conflict.
    """
    delivery = await get_delivery(session, delivery_id)
    reason = refusal(CommandAction.START, delivery)
    if reason is not None:
        raise Conflict(reason)
    vehicle = delivery.vehicle
    busy = await active_delivery_of(session, vehicle.id, other_than=delivery.id)
    if busy is not None:
        raise Conflict(
            f"vehicle {vehicle.name!r} is flying delivery {busy.id} ({busy.status.value})"
        )
    await fleet.refresh(session, settings, [vehicle])
    if vehicle.ops_status is OpsStatus.IN_FLIGHT:
        # No delivery under way (checked above): the last one ended while its link was down.
        fleet.set_status(session, SYSTEM, vehicle, OpsStatus.AVAILABLE)
    blocked = fleet.start_refusal(vehicle)
    if blocked is not None:
        raise Conflict(blocked)
    # The vehicle's limits, and the zones, may have changed since the route was planned.
    check_route_for(delivery.route(), vehicle, settings)
    await airspace.check_route(session, settings, delivery.route(), envelope_of(vehicle, settings))
    await deconfliction.check_start(session, settings, delivery, utc_now(), earliest=earliest)
    await transition(
        session,
        delivery,
        DeliveryStatus.STARTING,
        expect=(DeliveryStatus.PLANNED,),
        what=f"delivery {delivery.id}",
        why="only a planned delivery can be started",
        started_at=utc_now(),
        started_by_id=actor.user_id,
    )
    fleet.set_status(session, actor, vehicle, OpsStatus.IN_FLIGHT)
    command = await _record_and_dispatch(session, dispatcher, actor, delivery, CommandAction.START)
    return delivery, command
