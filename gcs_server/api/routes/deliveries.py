from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query, status

from skydrop_contracts.enums import CommandAction, DeliveryStatus

from ...schemas.common import Page
from ...schemas.deliveries import (
    CommandCreate,
    CommandOut,
    DeliveryCreate,
    DeliveryDetail,
    DeliveryOut,
    DeliverySummary,
    StartOut,
)
from ...services import commands, deliveries
from ...services.audit import Actor
from ..deps import DispatcherDep, OperatorDep, SessionDep, SettingsDep, UserDep
from .params import ERRORS, CreatedDep, PageDep, PathId

router = APIRouter(prefix="/deliveries", tags=["deliveries"], responses=ERRORS)


@router.get("", response_model=Page[DeliverySummary])
async def list_deliveries(
    _user: UserDep,
    session: SessionDep,
    page: PageDep,
    created: CreatedDep,
    status_: Annotated[
        list[DeliveryStatus], Query(alias="status", description="any of these statuses")
    ] = [],  # noqa: B006
    vehicle_id: Annotated[int | None, Query(ge=1, le=2**31 - 1)] = None,
    parcel_id: Annotated[int | None, Query(ge=1, le=2**31 - 1)] = None,
) -> Page[DeliverySummary]:
    """Deliveries, newest first."""
    where = deliveries.DeliveryFilter(
        status=status_,
        vehicle_id=vehicle_id,
        parcel_id=parcel_id,
        created_from=created.created_from,
        created_to=created.created_to,
    )
    rows, total = await deliveries.list_deliveries(session, where, page.limit, page.offset)
    items = [DeliverySummary.model_validate(d) for d in rows]
    return Page(items=items, total=total, limit=page.limit, offset=page.offset)


@router.post("", response_model=DeliveryOut, status_code=status.HTTP_201_CREATED)
async def create_delivery(
    body: DeliveryCreate, user: OperatorDep, settings: SettingsDep, session: SessionDep
) -> DeliveryOut:
    """Plan a delivery of a parcel by a vehicle along delivery points dp_1 (start) … dp_n (destination).

    The route is checked against the limits and the vehicle's battery for the round trip.
    """
    delivery = await deliveries.create_delivery(
        session,
        settings,
        Actor.of(user),
        parcel_id=body.parcel_id,
        vehicle_id=body.vehicle_id,
        points=body.points,
        landing=body.landing,
    )
    return DeliveryOut.model_validate(delivery)


@router.get("/{delivery_id}", response_model=DeliveryDetail)
async def get_delivery(delivery_id: PathId, _user: UserDep, session: SessionDep) -> DeliveryDetail:
    """A delivery with its parcel, vehicle, agent events, commands and flown track."""
    return DeliveryDetail.model_validate(await deliveries.get_detail(session, delivery_id))


@router.post("/{delivery_id}/start", response_model=StartOut, status_code=status.HTTP_202_ACCEPTED)
async def start_delivery(
    delivery_id: PathId,
    user: OperatorDep,
    settings: SettingsDep,
    dispatcher: DispatcherDep,
    session: SessionDep,
    earliest: Annotated[
        bool,
        Query(description="on a conflict with an active delivery, say the earliest free start"),
    ] = False,
) -> StartOut:
    """Start a planned delivery: it becomes ``starting`` and a ``start`` command is sent (pending until the agent answers).

    Its 4-D volume (route corridor over its estimated time window, out and back) is checked
    against every active delivery's: a conflict is a 409 naming the other delivery, where and when.
    """
    delivery, command = await commands.start_delivery(
        session, settings, dispatcher, Actor.of(user), delivery_id, earliest=earliest
    )
    return StartOut(
        delivery=DeliveryOut.model_validate(delivery), command=CommandOut.model_validate(command)
    )


@router.post(
    "/{delivery_id}/commands", response_model=CommandOut, status_code=status.HTTP_202_ACCEPTED
)
async def send_command(
    delivery_id: PathId,
    body: CommandCreate,
    user: OperatorDep,
    dispatcher: DispatcherDep,
    session: SessionDep,
) -> CommandOut:
    """Hold, resume, land, return home or abort. Recorded as pending until the agent reports its result."""
    command = await commands.issue_command(
        session, dispatcher, Actor.of(user), delivery_id, CommandAction(body.action.value)
    )
    return CommandOut.model_validate(command)


@router.post("/{delivery_id}/cancel", response_model=DeliveryOut)
async def cancel_delivery(
    delivery_id: PathId, user: OperatorDep, session: SessionDep
) -> DeliveryOut:
    """Cancel a delivery that has not started; the parcel can be sent again."""
    return DeliveryOut.model_validate(
        await deliveries.cancel_delivery(session, Actor.of(user), delivery_id)
    )
