"""Zones and known obstacles: create, change, delete, list, import; every write is audited."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime
from typing import TypeVar

from sqlalchemy import Select, or_, select
from sqlalchemy.ext.asyncio import AsyncSession

from ..airspace.shapes import ZoneError, check_geometry
from ..config import Settings
from ..errors import Invalid, NotFound
from ..models import Zone, ZoneKind
from ..schemas.zones import ZoneIn
from . import audit
from .audit import Actor
from .paging import paginate

T = TypeVar("T")


@dataclass(frozen=True, slots=True)
class ZoneFilter:
    kind: Sequence[ZoneKind] = ()
    #: Active at some time in [active_from, active_to].
    active_from: datetime | None = None
    active_to: datetime | None = None


def _where_active(query: Select[T], start: datetime | None, end: datetime | None) -> Select[T]:
    if end is not None:
        query = query.where(or_(Zone.active_from.is_(None), Zone.active_from <= end))
    if start is not None:
        query = query.where(or_(Zone.active_until.is_(None), Zone.active_until >= start))
    return query


async def list_zones(
    session: AsyncSession, where: ZoneFilter, limit: int, offset: int
) -> tuple[Sequence[Zone], int]:
    query = select(Zone).order_by(Zone.id)
    if where.kind:
        query = query.where(Zone.kind.in_(where.kind))
    return await paginate(
        session, _where_active(query, where.active_from, where.active_to), limit, offset
    )


async def active_between(session: AsyncSession, start: datetime, end: datetime) -> list[Zone]:
    """Every zone active at some time in [start, end]."""
    return list((await session.scalars(_where_active(select(Zone), start, end))).all())


async def all_zones(session: AsyncSession) -> list[Zone]:
    return list((await session.scalars(select(Zone).order_by(Zone.id))).all())


async def get_zone(session: AsyncSession, zone_id: int) -> Zone:
    zone = await session.get(Zone, zone_id)
    if zone is None:
        raise NotFound(f"zone {zone_id} does not exist")
    return zone


def checked(data: ZoneIn, settings: Settings, label: str = "") -> ZoneIn:
    """The zone if its outline is acceptable; else a 422 naming the problem (and ``label``)."""
    try:
        check_geometry(data.geometry.model_dump(), settings.zone_max_vertices)
    except ZoneError as exc:
        raise Invalid(f"{label}{exc.message}", field="geometry") from None
    return data


def _fields(data: ZoneIn) -> dict[str, object]:
    return {**data.model_dump(exclude={"geometry"}), "geometry": data.geometry.model_dump()}


def _audit_detail(zone: Zone) -> dict[str, object]:
    return {"name": zone.name, "kind": zone.kind.value, "shape": zone.geometry["type"]}


async def create_zones(
    session: AsyncSession,
    actor: Actor,
    items: Sequence[ZoneIn],
    *,
    source: str = "api",
) -> list[Zone]:
    """Store already ``checked`` zones in one transaction: all or none."""
    zones = [Zone(**_fields(data), created_by_id=actor.user_id) for data in items]
    session.add_all(zones)
    await session.flush()
    for zone in zones:
        audit.record(
            session, actor, "zone.create", "zone", zone.id, source=source, **_audit_detail(zone)
        )
    await session.commit()
    return zones


async def replace_zone(
    session: AsyncSession, settings: Settings, actor: Actor, zone_id: int, data: ZoneIn
) -> Zone:
    zone = await get_zone(session, zone_id)
    for name, value in _fields(checked(data, settings)).items():
        setattr(zone, name, value)
    audit.record(session, actor, "zone.update", "zone", zone.id, **_audit_detail(zone))
    await session.commit()
    await session.refresh(zone)
    return zone


async def delete_zone(session: AsyncSession, actor: Actor, zone_id: int) -> Zone:
    """Delete the zone; returns it as it was."""
    zone = await get_zone(session, zone_id)
    audit.record(session, actor, "zone.delete", "zone", zone.id, **_audit_detail(zone))
    await session.delete(zone)
    await session.commit()
    return zone


async def import_zones(
    session: AsyncSession,
    settings: Settings,
    actor: Actor,
    items: Sequence[tuple[str, ZoneIn]],
    source: str,
) -> list[Zone]:
    """Zones read from a file, each labelled for the error message: all are stored or none."""
    return await create_zones(
        session,
        actor,
        [checked(data, settings, f"{label}: ") for label, data in items],
        source=source,
    )
