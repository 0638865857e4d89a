from __future__ import annotations

from fastapi import APIRouter

from ...schemas.vehicles import CurrentDelivery, FleetVehicle, VehicleOut
from ...services import fleet
from ..deps import SessionDep, SettingsDep, UserDep
from .params import ERRORS

router = APIRouter(prefix="/fleet", tags=["fleet"], responses=ERRORS)


@router.get("", response_model=list[FleetVehicle])
async def list_fleet(
    _user: UserDep, settings: SettingsDep, session: SessionDep
) -> list[FleetVehicle]:
    """Every vehicle with its operational status, battery and current delivery (with its progress)."""
    entries = await fleet.fleet(session, settings)
    return [
        FleetVehicle(
            vehicle=VehicleOut.model_validate(entry.vehicle),
            delivery=None
            if entry.delivery is None
            else CurrentDelivery.model_validate(
                {
                    "id": entry.delivery.id,
                    "status": entry.delivery.status,
                    "agent_state": entry.delivery.agent_state,
                    "started_at": entry.delivery.started_at,
                    "estimated_flight_time_s": entry.delivery.estimated_flight_time_s,
                    "progress": fleet.progress_of(entry.delivery),
                }
            ),
        )
        for entry in entries
    ]
