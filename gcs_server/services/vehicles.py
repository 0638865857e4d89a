"""The fleet: registering vehicles, their agent tokens and flight limits."""

from __future__ import annotations

from collections.abc import Sequence

from sqlalchemy import func, select
from sqlalchemy.ext.asyncio import AsyncSession

from ..config import Settings
from ..errors import Conflict, NotFound
from ..models import Vehicle
from ..schemas.vehicles import FlightLimits, VehicleCreate, VehicleUpdate
from ..security import hash_secret, new_secret, secret_matches, split_vehicle_token, vehicle_token
from . import audit
from .audit import Actor
from .paging import paginate


async def get_vehicle(session: AsyncSession, vehicle_id: int) -> Vehicle:
    vehicle = await session.get(Vehicle, vehicle_id)
    if vehicle is None:
        raise NotFound(f"vehicle {vehicle_id} does not exist")
    return vehicle


async def list_vehicles(
    session: AsyncSession, limit: int, offset: int
) -> tuple[Sequence[Vehicle], int]:
    return await paginate(session, select(Vehicle).order_by(Vehicle.name), limit, offset)


async def _ensure_name_free(
    session: AsyncSession, name: str, vehicle_id: int | None = None
) -> None:
    query = select(Vehicle.id).where(func.lower(Vehicle.name) == name.lower())
    existing = (await session.scalars(query)).first()
    if existing is not None and existing != vehicle_id:
        raise Conflict(f"a vehicle named {name!r} exists (id {existing})")


def _apply_limits(vehicle: Vehicle, limits: FlightLimits) -> list[str]:
    changed = []
    for field, value in limits.model_dump(exclude_none=True).items():
        if getattr(vehicle, field) != value:
            setattr(vehicle, field, value)
            changed.append(field)
    return changed


async def register_vehicle(
    session: AsyncSession, settings: Settings, actor: Actor, data: VehicleCreate
) -> tuple[Vehicle, str]:
    """Create a vehicle; returns it and its agent token, which is not stored and never shown again."""
    await _ensure_name_free(session, data.name)
    secret = new_secret()
    vehicle = Vehicle(
        name=data.name,
        description=data.description,
        token_hash=hash_secret(secret),
        home_lat=data.home.lat,
        home_lon=data.home.lon,
        home_alt_amsl=data.home.alt_amsl,
        flight_time_s=settings.vehicle_flight_time_s,
        cruise_speed_m_s=settings.vehicle_cruise_speed_m_s,
        climb_speed_m_s=settings.vehicle_climb_speed_m_s,
        descent_speed_m_s=settings.vehicle_descent_speed_m_s,
        max_payload_kg=settings.vehicle_max_payload_kg,
        battery_reserve_pct=settings.vehicle_battery_reserve_pct,
    )
    _apply_limits(vehicle, data.limits)
    session.add(vehicle)
    await session.flush()
    audit.record(session, actor, "vehicle.create", "vehicle", vehicle.id, name=vehicle.name)
    await session.commit()
    return vehicle, vehicle_token(vehicle.id, secret)


async def update_vehicle(
    session: AsyncSession, actor: Actor, vehicle_id: int, data: VehicleUpdate
) -> Vehicle:
    vehicle = await get_vehicle(session, vehicle_id)
    changed: list[str] = []
    if data.name is not None and data.name != vehicle.name:
        await _ensure_name_free(session, data.name, vehicle.id)
        vehicle.name = data.name
        changed.append("name")
    if data.description is not None and data.description != vehicle.description:
        vehicle.description = data.description
        changed.append("description")
    if data.home is not None and data.home != vehicle.home:
        vehicle.home_lat, vehicle.home_lon, vehicle.home_alt_amsl = (
            data.home.lat,
            data.home.lon,
            data.home.alt_amsl,
        )
        changed.append("home")
    if data.limits is not None:
        changed += _apply_limits(vehicle, data.limits)
    if data.disabled is not None and data.disabled != vehicle.disabled:
        vehicle.disabled = data.disabled
        changed.append("disabled")
    audit.record(session, actor, "vehicle.update", "vehicle", vehicle.id, changed=changed)
    await session.commit()
    return vehicle


async def rotate_token(session: AsyncSession, actor: Actor, vehicle_id: int) -> tuple[Vehicle, str]:
    """A new agent token; the old one stops working at once."""
    vehicle = await get_vehicle(session, vehicle_id)
    secret = new_secret()
    vehicle.token_hash = hash_secret(secret)
    audit.record(session, actor, "vehicle.rotate_token", "vehicle", vehicle.id)
    await session.commit()
    return vehicle, vehicle_token(vehicle.id, secret)


async def authenticate_vehicle_token(session: AsyncSession, token: str) -> Vehicle | None:
    """The enabled vehicle an agent token belongs to, or None. Looks up by id, compares in constant time."""
    parsed = split_vehicle_token(token)
    if parsed is None:
        return None
    vehicle_id, secret = parsed
    vehicle = await session.get(Vehicle, vehicle_id)
    if vehicle is None or vehicle.disabled or not secret_matches(secret, vehicle.token_hash):
        return None
    return vehicle
