"""Query and path parameters shared by the routers."""

from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime
from typing import Annotated

from fastapi import Depends, Path, Query
from pydantic import AwareDatetime

from ...schemas.common import ErrorOut

#: Path ids, bounded like the columns they address.
PathId = Annotated[int, Path(ge=1, le=2**31 - 1)]

#: Error answers documented on every route (the body is always ``{"detail": "..."}``).
ERRORS: dict[int | str, dict[str, object]] = {
    code: {"model": ErrorOut} for code in (400, 401, 403, 404, 409, 413, 422, 429)
}


@dataclass(frozen=True, slots=True)
class PageParams:
    limit: int
    offset: int


def _page(
    limit: Annotated[int, Query(ge=1, le=500, description="rows per page")] = 50,
    offset: Annotated[int, Query(ge=0, le=1_000_000_000, description="rows to skip")] = 0,
) -> PageParams:
    return PageParams(limit=limit, offset=offset)


PageDep = Annotated[PageParams, Depends(_page)]


@dataclass(frozen=True, slots=True)
class CreatedRange:
    created_from: datetime | None
    created_to: datetime | None


def _created(
    created_from: Annotated[
        AwareDatetime | None, Query(description="created at or after (ISO 8601 with zone)")
    ] = None,
    created_to: Annotated[
        AwareDatetime | None, Query(description="created before (ISO 8601 with zone)")
    ] = None,
) -> CreatedRange:
    return CreatedRange(created_from=created_from, created_to=created_to)


CreatedDep = Annotated[CreatedRange, Depends(_created)]
