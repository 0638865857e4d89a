"""Status changes that hold under concurrent requests.

A status moves with one ``UPDATE … WHERE status IN (expected)``: of two
requests racing (start and cancel, two deliveries for one parcel) exactly one
wins and the other gets a 409 with the state it found.
"""

from __future__ import annotations

from collections.abc import Sequence
from enum import StrEnum
from typing import Any

from sqlalchemy import update
from sqlalchemy.ext.asyncio import AsyncSession

from ..errors import Conflict
from ..models import Delivery, Parcel, utc_now


async def transition(
    session: AsyncSession,
    row: Parcel | Delivery,
    status: StrEnum,
    *,
    expect: Sequence[StrEnum],
    what: str,
    why: str = "",
    **values: Any,
) -> None:
    model = type(row)
    now = utc_now()
    if isinstance(row, Parcel):
        values.setdefault("status_changed_at", now)
    result = await session.execute(
        update(model)
        .where(model.id == row.id, model.status.in_(expect))
        .values(status=status, updated_at=now, **values)
        .execution_options(synchronize_session=False)
    )
    await session.refresh(row)
    if result.rowcount != 1:  # type: ignore[attr-defined]
        raise Conflict(f"{what} is {row.status.value}" + (f"; {why}" if why else ""))
