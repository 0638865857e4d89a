"""Vehicle presence in the database: status, last seen, agent version.

The process holding a vehicle's link writes its status and last-seen time
(again every few seconds, so a status a slower process wrote over is set
right); any process marks offline the vehicles nobody has written for longer
than the offline time (their GCS process died with the link).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from datetime import datetime, timedelta

from sqlalchemy import bindparam, select, update
from sqlalchemy.ext.asyncio import AsyncSession

from skydrop_contracts.enums import VehicleStatus

from ..models import Vehicle, utc_now


@dataclass(frozen=True, slots=True)
class Seen:
    vehicle_id: int
    status: VehicleStatus
    last_seen_at: datetime
    battery_pct: float | None = None


@dataclass(frozen=True, slots=True)
class Credentials:
    token_hash: str
    disabled: bool


async def mark_connected(session: AsyncSession, vehicle_id: int, agent_version: str) -> None:
    await session.execute(
        update(Vehicle)
        .where(Vehicle.id == vehicle_id)
        .values(status=VehicleStatus.ONLINE, last_seen_at=utc_now(), agent_version=agent_version)
    )
    await session.commit()


async def mark_seen(session: AsyncSession, seen: Sequence[Seen]) -> None:
    """Write the status and last-seen time of the vehicles this process holds, in one statement."""
    if not seen:
        return
    statement = (
        update(Vehicle.__table__)  # type: ignore[arg-type]
        .where(Vehicle.__table__.c.id == bindparam("vid"))
        .values(
            status=bindparam("new_status"),
            last_seen_at=bindparam("seen_at"),
            battery_pct=bindparam("battery"),
        )
    )
    rows = [
        {
            "vid": s.vehicle_id,
            "new_status": s.status,
            "seen_at": s.last_seen_at,
            "battery": s.battery_pct,
        }
        for s in seen
    ]
    await session.execute(statement, rows)
    await session.commit()


async def credentials(session: AsyncSession, vehicle_ids: Iterable[int]) -> dict[int, Credentials]:
    """Token hash and disabled flag now, so a rotated token or a disabled vehicle ends its link."""
    rows = await session.execute(
        select(Vehicle.id, Vehicle.token_hash, Vehicle.disabled).where(
            Vehicle.id.in_(list(vehicle_ids))
        )
    )
    return {vid: Credentials(token_hash, disabled) for vid, token_hash, disabled in rows}


async def mark_offline(session: AsyncSession, vehicle_id: int) -> None:
    await session.execute(
        update(Vehicle).where(Vehicle.id == vehicle_id).values(status=VehicleStatus.OFFLINE)
    )
    await session.commit()


async def sweep_silent(
    session: AsyncSession, offline_after_s: float, held: Iterable[int]
) -> list[tuple[int, datetime | None]]:
    """Mark offline every vehicle not held here and not seen for ``offline_after_s``; returns them."""
    cutoff = utc_now() - timedelta(seconds=offline_after_s)
    query = select(Vehicle.id, Vehicle.last_seen_at).where(
        Vehicle.status != VehicleStatus.OFFLINE,
        (Vehicle.last_seen_at.is_(None)) | (Vehicle.last_seen_at < cutoff),
        Vehicle.id.not_in(list(held)),
    )
    gone: list[tuple[int, datetime | None]] = []
    for vehicle_id, last_seen_at in (await session.execute(query)).all():
        result = await session.execute(
            update(Vehicle)
            .where(Vehicle.id == vehicle_id, Vehicle.status != VehicleStatus.OFFLINE)
            .values(status=VehicleStatus.OFFLINE)
            .execution_options(synchronize_session=False)
        )
        if result.rowcount == 1:  # type: ignore[attr-defined]
            gone.append((vehicle_id, last_seen_at))
    await session.commit()
    return gone


async def all_presence(session: AsyncSession) -> list[tuple[int, VehicleStatus, datetime | None]]:
    """Every vehicle with its stored status and last-seen time, for a browser's first ``state``."""
    rows = await session.execute(
        select(Vehicle.id, Vehicle.status, Vehicle.last_seen_at).order_by(Vehicle.id)
    )
    return [(vehicle_id, status, last_seen_at) for vehicle_id, status, last_seen_at in rows]
