from __future__ import annotations

from fastapi import APIRouter
from pydantic import BaseModel, Field

from ... import __version__
from ..deps import SettingsDep

router = APIRouter(tags=["config"])


class UiConfigOut(BaseModel):
    """Settings the browser UI needs; nothing secret."""

    version: str
    map_tile_url: str = Field(
        description="XYZ tile URL template; empty: draw the map without tiles"
    )
    alt_amsl_min_m: float
    alt_amsl_max_m: float
    max_height_above_start_m: float
    min_point_spacing_m: float
    max_route_points: int
    landing_allowance_s: float
    max_parcel_weight_kg: float
    telemetry_stale_s: float
    telemetry_offline_s: float
    command_timeout_s: float


@router.get("/config", response_model=UiConfigOut)
async def get_config(settings: SettingsDep) -> UiConfigOut:
    shared = settings.model_dump(include=set(UiConfigOut.model_fields) - {"version"})
    return UiConfigOut(version=__version__, **shared)
