from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query, status

from skydrop_contracts.enums import ParcelStatus

from ...schemas.common import Page, SearchText
from ...schemas.parcels import ParcelCreate, ParcelOut, ParcelUpdate
from ...services import parcels
from ...services.audit import Actor
from ..deps import OperatorDep, SessionDep, SettingsDep, UserDep
from .params import ERRORS, CreatedDep, PageDep, PathId

router = APIRouter(prefix="/parcels", tags=["parcels"], responses=ERRORS)


@router.get("", response_model=Page[ParcelOut])
async def list_parcels(
    _user: UserDep,
    session: SessionDep,
    page: PageDep,
    created: CreatedDep,
    status_: Annotated[
        list[ParcelStatus], Query(alias="status", description="any of these statuses")
    ] = [],  # noqa: B006
    q: Annotated[
        SearchText | None, Query(description="text in tracking code, recipient or address")
    ] = None,
) -> Page[ParcelOut]:
    where = parcels.ParcelFilter(
        status=status_,
        text=q or None,
        created_from=created.created_from,
        created_to=created.created_to,
    )
    rows, total = await parcels.list_parcels(session, where, page.limit, page.offset)
    return Page(
        items=[ParcelOut.model_validate(p) for p in rows],
        total=total,
        limit=page.limit,
        offset=page.offset,
    )


@router.post("", response_model=ParcelOut, status_code=status.HTTP_201_CREATED)
async def create_parcel(
    body: ParcelCreate, user: OperatorDep, settings: SettingsDep, session: SessionDep
) -> ParcelOut:
    """Register a parcel; it gets a tracking code and the status ``registered``."""
    return ParcelOut.model_validate(
        await parcels.create_parcel(session, settings, Actor.of(user), body)
    )


@router.get("/{parcel_id}", response_model=ParcelOut)
async def get_parcel(parcel_id: PathId, _user: UserDep, session: SessionDep) -> ParcelOut:
    return ParcelOut.model_validate(await parcels.get_parcel(session, parcel_id))


@router.patch("/{parcel_id}", response_model=ParcelOut)
async def update_parcel(
    parcel_id: PathId,
    body: ParcelUpdate,
    user: OperatorDep,
    settings: SettingsDep,
    session: SessionDep,
) -> ParcelOut:
    """Change a parcel that is not in the air or finished."""
    return ParcelOut.model_validate(
        await parcels.update_parcel(session, settings, Actor.of(user), parcel_id, body)
    )


@router.post("/{parcel_id}/cancel", response_model=ParcelOut)
async def cancel_parcel(parcel_id: PathId, user: OperatorDep, session: SessionDep) -> ParcelOut:
    """Cancel a parcel on the ground; a planned delivery of it is cancelled too."""
    return ParcelOut.model_validate(await parcels.cancel_parcel(session, Actor.of(user), parcel_id))
