from __future__ import annotations

from fastapi import APIRouter, status

from ...schemas.common import Page
from ...schemas.vehicles import (
    OpsStatusUpdate,
    VehicleCreate,
    VehicleOut,
    VehicleRegistered,
    VehicleUpdate,
)
from ...services import fleet, vehicles
from ...services.audit import Actor
from ..deps import AdminDep, SessionDep, SettingsDep, UserDep
from .params import ERRORS, PageDep, PathId

router = APIRouter(prefix="/vehicles", tags=["vehicles"], responses=ERRORS)


@router.get("", response_model=Page[VehicleOut])
async def list_vehicles(_user: UserDep, session: SessionDep, page: PageDep) -> Page[VehicleOut]:
    rows, total = await vehicles.list_vehicles(session, page.limit, page.offset)
    return Page(
        items=[VehicleOut.model_validate(v) for v in rows],
        total=total,
        limit=page.limit,
        offset=page.offset,
    )


@router.post("", response_model=VehicleRegistered, status_code=status.HTTP_201_CREATED)
async def register_vehicle(
    body: VehicleCreate, admin: AdminDep, settings: SettingsDep, session: SessionDep
) -> VehicleRegistered:
    """Register a vehicle. The answer holds its agent token: it is shown this once and stored only hashed."""
    vehicle, token = await vehicles.register_vehicle(session, settings, Actor.of(admin), body)
    return VehicleRegistered(vehicle=VehicleOut.model_validate(vehicle), token=token)


@router.get("/{vehicle_id}", response_model=VehicleOut)
async def get_vehicle(vehicle_id: PathId, _user: UserDep, session: SessionDep) -> VehicleOut:
    return VehicleOut.model_validate(await vehicles.get_vehicle(session, vehicle_id))


@router.patch("/{vehicle_id}", response_model=VehicleOut)
async def update_vehicle(
    vehicle_id: PathId, body: VehicleUpdate, admin: AdminDep, session: SessionDep
) -> VehicleOut:
    vehicle = await vehicles.update_vehicle(session, Actor.of(admin), vehicle_id, body)
    return VehicleOut.model_validate(vehicle)


@router.post("/{vehicle_id}/token", response_model=VehicleRegistered)
async def rotate_token(
    vehicle_id: PathId, admin: AdminDep, session: SessionDep
) -> VehicleRegistered:
    """Issue a new agent token; the old one stops working at once."""
    vehicle, token = await vehicles.rotate_token(session, Actor.of(admin), vehicle_id)
    return VehicleRegistered(vehicle=VehicleOut.model_validate(vehicle), token=token)


@router.put("/{vehicle_id}/ops-status", response_model=VehicleOut)
async def set_ops_status(
    vehicle_id: PathId,
    body: OpsStatusUpdate,
    admin: AdminDep,
    settings: SettingsDep,
    session: SessionDep,
) -> VehicleOut:
    """Put a vehicle into maintenance (with a reason; no delivery may start) or make it available."""
    vehicle = await fleet.update_status(session, settings, Actor.of(admin), vehicle_id, body)
    return VehicleOut.model_validate(vehicle)
