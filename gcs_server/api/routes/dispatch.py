from __future__ import annotations

from fastapi import APIRouter, status

from ...schemas.dispatch import (
    ApplyOut,
    ApplyRequest,
    AssignmentOut,
    PadCreate,
    PadOut,
    PlanOut,
    PlanRequest,
    QueuedParcelOut,
    UnplacedOut,
)
from ...schemas.parcels import ParcelOut
from ...services import dispatching
from ...services.audit import Actor
from ..deps import OperatorDep, SessionDep, SettingsDep, UserDep
from .params import ERRORS

router = APIRouter(tags=["dispatch"], responses=ERRORS)


@router.get("/pads", response_model=list[PadOut])
async def list_pads(_user: UserDep, session: SessionDep) -> list[PadOut]:
    return [PadOut.model_validate(pad) for pad in await dispatching.list_pads(session)]


@router.post("/pads", response_model=PadOut, status_code=status.HTTP_201_CREATED)
async def create_pad(body: PadCreate, user: OperatorDep, session: SessionDep) -> PadOut:
    """Register a destination pad: parcels name it and dispatch routes end on it."""
    return PadOut.model_validate(await dispatching.create_pad(session, Actor.of(user), body))


@router.get("/dispatch/queue", response_model=list[QueuedParcelOut])
async def dispatch_queue(_user: UserDep, session: SessionDep) -> list[QueuedParcelOut]:
    """Registered parcels with a destination pad, waiting for a vehicle: by priority, then age."""
    return [
        QueuedParcelOut(parcel=ParcelOut.model_validate(parcel), pad=PadOut.model_validate(pad))
        for parcel, pad in await dispatching.queue(session)
    ]


@router.post("/dispatch/plan", response_model=PlanOut)
async def plan(
    body: PlanRequest, _user: OperatorDep, settings: SettingsDep, session: SessionDep
) -> PlanOut:
    """Propose a vehicle and route for each queued parcel, explaining each choice and each parcel left over.

    Nothing is created; ``/dispatch/apply`` does that.
    """
    result = await dispatching.make_plan(session, settings, body.parcel_ids)
    codes = {pid: parcel.tracking_code for pid, parcel in result.parcels.items()}
    return PlanOut(
        assignments=[
            AssignmentOut(
                parcel_id=a.parcel_id,
                tracking_code=codes[a.parcel_id],
                vehicle_id=a.vehicle_id,
                vehicle_name=result.vehicles[a.vehicle_id].name,
                pad_id=result.parcels[a.parcel_id].destination_pad_id or 0,
                points=a.points,
                distance_m=a.distance_m,
                round_trip_s=a.round_trip_s,
                usable_s=a.usable_s,
                why=a.why,
            )
            for a in result.plan.assignments
        ],
        unplaced=[
            UnplacedOut(parcel_id=u.parcel_id, tracking_code=codes[u.parcel_id], why=u.why)
            for u in result.plan.unplaced
        ],
    )


@router.post("/dispatch/apply", response_model=ApplyOut, status_code=status.HTTP_201_CREATED)
async def apply(
    body: ApplyRequest, user: OperatorDep, settings: SettingsDep, session: SessionDep
) -> ApplyOut:
    """Create the planned deliveries of a proposal: all of them, or none with the reason (409/422)."""
    created = await dispatching.apply(session, settings, Actor.of(user), body.assignments)
    return ApplyOut(delivery_ids=[d.id for d in created])
