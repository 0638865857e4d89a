"""The audit log: every write records who did what to which entity, in the same transaction."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime
from typing import Any

from sqlalchemy import select
from sqlalchemy.ext.asyncio import AsyncSession

from skydrop_contracts.enums import Role

from ..models import AuditEntry, User
from .paging import paginate


@dataclass(frozen=True, slots=True)
class Actor:
    """Who is acting: an operator, a vehicle (its agent) or the system (CLI, timers)."""

    name: str
    user_id: int | None = None
    role: Role | None = None

    @classmethod
    def of(cls, user: User) -> Actor:
        return cls(name=user.username, user_id=user.id, role=user.role)

    @classmethod
    def vehicle(cls, vehicle_id: int) -> Actor:
        return cls(name=f"vehicle:{vehicle_id}")


SYSTEM = Actor(name="system")


def record(
    session: AsyncSession,
    actor: Actor,
    action: str,
    entity_type: str,
    entity_id: int | str | None,
    /,
    **detail: Any,
) -> None:
    """Add an audit entry to the session; it is committed with the change it describes."""
    session.add(
        AuditEntry(
            user_id=actor.user_id,
            actor=actor.name,
            action=action,
            entity_type=entity_type,
            entity_id=None if entity_id is None else str(entity_id),
            detail=detail,
        )
    )


@dataclass(frozen=True, slots=True)
class AuditFilter:
    entity_type: str | None = None
    entity_id: str | None = None
    user_id: int | None = None
    action: str | None = None
    since: datetime | None = None
    until: datetime | None = None


async def list_entries(
    session: AsyncSession, where: AuditFilter, limit: int, offset: int
) -> tuple[Sequence[AuditEntry], int]:
    query = select(AuditEntry).order_by(AuditEntry.at.desc(), AuditEntry.id.desc())
    if where.entity_type is not None:
        query = query.where(AuditEntry.entity_type == where.entity_type)
    if where.entity_id is not None:
        query = query.where(AuditEntry.entity_id == where.entity_id)
    if where.user_id is not None:
        query = query.where(AuditEntry.user_id == where.user_id)
    if where.action is not None:
        query = query.where(AuditEntry.action == where.action)
    if where.since is not None:
        query = query.where(AuditEntry.at >= where.since)
    if where.until is not None:
        query = query.where(AuditEntry.at < where.until)
    return await paginate(session, query, limit, offset)
