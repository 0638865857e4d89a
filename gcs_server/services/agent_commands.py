"""Closing commands: by the agent's result, by a timeout, or at once when the vehicle is offline.

A ``start`` that does not succeed puts its delivery back from ``starting`` to
``planned`` (its parcel stays assigned), so the operator can start it again;
if the agent took off regardless, its events move the delivery on as usual.
A result that arrives after the timeout still records what the agent did.
"""

from __future__ import annotations

import uuid
from collections.abc import Collection, Sequence
from dataclasses import dataclass
from datetime import datetime, timedelta

from sqlalchemy import select, update
from sqlalchemy.ext.asyncio import AsyncSession

from skydrop_contracts.enums import CommandAction, CommandStatus, DeliveryStatus
from skydrop_contracts.link import CommandResult

from ..errors import NotFound
from ..models import CommandRecord, Delivery, OpsStatus, utc_now
from . import audit, fleet
from .audit import SYSTEM, Actor


@dataclass(frozen=True, slots=True)
class ClosedCommand:
    command: CommandRecord
    #: The delivery, when a failed start put it back to ``planned``.
    replanned: Delivery | None


async def pending_commands(
    session: AsyncSession, vehicle_ids: Collection[int]
) -> Sequence[CommandRecord]:
    """Pending commands of these vehicles, oldest first."""
    if not vehicle_ids:
        return []
    query = (
        select(CommandRecord)
        .where(
            CommandRecord.vehicle_id.in_(vehicle_ids), CommandRecord.status == CommandStatus.PENDING
        )
        .order_by(CommandRecord.issued_at, CommandRecord.id)
    )
    return (await session.scalars(query)).all()


async def close_with_result(
    session: AsyncSession,
    vehicle_id: int,
    result: CommandResult,
    received_at: datetime,
    timeout_s: float,
) -> ClosedCommand | None:
    """Close the command with the agent's result; None if it was closed by a result already."""
    try:
        command_id = uuid.UUID(result.command_id)
    except ValueError:
        command_id = None
    command = (
        await session.scalars(select(CommandRecord).where(CommandRecord.command_id == command_id))
    ).first()
    if command is None or command.vehicle_id != vehicle_id:
        raise NotFound(f"command {result.command_id} is not a command of this vehicle")
    if command.status not in (CommandStatus.PENDING, CommandStatus.TIMED_OUT):
        return None
    message = result.message or ("done" if result.ok else "refused")
    if command.status is CommandStatus.TIMED_OUT:
        late_s = (received_at - command.issued_at).total_seconds()
        message = f"{message} (answered {late_s:.1f} s after it was issued, past the {timeout_s:g} s timeout)"
    command.status = CommandStatus.SUCCEEDED if result.ok else CommandStatus.FAILED
    command.answered_at = received_at
    command.result_message = message[:1000]
    audit.record(
        session, Actor.vehicle(vehicle_id), "command.result", "command", str(command.command_id),
        status=command.status.value, message=command.result_message,
    )  # fmt: skip
    replanned = None if result.ok else await _replan_failed_start(session, command)
    await session.commit()
    return ClosedCommand(command, replanned)


async def close_unsent(
    session: AsyncSession, command_pk: int, message: str
) -> ClosedCommand | None:
    """Fail a pending command that cannot reach its vehicle; None if it was closed meanwhile."""
    closed = await session.execute(
        update(CommandRecord)
        .where(CommandRecord.id == command_pk, CommandRecord.status == CommandStatus.PENDING)
        .values(status=CommandStatus.FAILED, answered_at=utc_now(), result_message=message[:1000])
        .execution_options(synchronize_session=False)
    )
    if closed.rowcount != 1:  # type: ignore[attr-defined]
        return None
    command = await session.get_one(CommandRecord, command_pk)
    audit.record(
        session, SYSTEM, "command.failed", "command", str(command.command_id), message=message
    )
    replanned = await _replan_failed_start(session, command)
    await session.commit()
    return ClosedCommand(command, replanned)


async def time_out_commands(session: AsyncSession, timeout_s: float) -> list[ClosedCommand]:
    """Mark commands pending for longer than ``timeout_s`` as timed out (once, across processes)."""
    cutoff = utc_now() - timedelta(seconds=timeout_s)
    stale = (
        await session.scalars(
            select(CommandRecord).where(
                CommandRecord.status == CommandStatus.PENDING, CommandRecord.issued_at < cutoff
            )
        )
    ).all()
    closed: list[ClosedCommand] = []
    message = f"no result from the agent within {timeout_s:g} s"
    for command in stale:
        updated = await session.execute(
            update(CommandRecord)
            .where(CommandRecord.id == command.id, CommandRecord.status == CommandStatus.PENDING)
            .values(status=CommandStatus.TIMED_OUT, result_message=message)
            .execution_options(synchronize_session=False)
        )
        if updated.rowcount != 1:  # type: ignore[attr-defined]
            continue  # another GCS process got there first, or the result came in
        await session.refresh(command)
        audit.record(session, SYSTEM, "command.timed_out", "command", str(command.command_id))
        closed.append(ClosedCommand(command, await _replan_failed_start(session, command)))
    await session.commit()
    return closed


async def _replan_failed_start(session: AsyncSession, command: CommandRecord) -> Delivery | None:
    if command.action is not CommandAction.START:
        return None
    replanned = await session.execute(
        update(Delivery)
        .where(Delivery.id == command.delivery_id, Delivery.status == DeliveryStatus.STARTING)
        .values(
            status=DeliveryStatus.PLANNED, started_at=None, started_by_id=None, updated_at=utc_now()
        )
        .execution_options(synchronize_session=False)
    )
    if replanned.rowcount != 1:  # type: ignore[attr-defined]
        return None
    delivery = await session.get(Delivery, command.delivery_id, populate_existing=True)
    if delivery is not None and delivery.vehicle.ops_status is OpsStatus.IN_FLIGHT:
        fleet.set_status(session, SYSTEM, delivery.vehicle, OpsStatus.AVAILABLE)
    audit.record(
        session, SYSTEM, "delivery.replanned", "delivery", command.delivery_id,
        reason=f"start {command.status.value}: {command.result_message}",
    )  # fmt: skip
    return delivery
