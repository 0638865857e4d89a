from __future__ import annotations

from fastapi import APIRouter
from pydantic import BaseModel, Field

from ... import __version__
from ..deps import RuntimeDep, SettingsDep

router = APIRouter(tags=["config"])


class UiConfigOut(BaseModel):
    """Settings the browser UI needs; nothing secret."""

    version: str
    map_tile_url: str = Field(
        description="XYZ tile URL template; empty: draw the map without tiles"
    )
    map_attribution: str = Field(description="credit for the map tiles (plain text)")
    map_max_native_zoom: int = Field(description="the deepest zoom the tiles exist for")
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


#: The tile route (api/routes/tiles.py) as the map's URL template.
LOCAL_TILE_URL = "/api/tiles/{z}/{x}/{y}"
#: How deep a tile server configured by URL is assumed to go (OpenStreetMap's servers do).
URL_TILES_MAX_ZOOM = 19


@router.get("/config", response_model=UiConfigOut)
async def get_config(settings: SettingsDep, runtime: RuntimeDep) -> UiConfigOut:
    own = {"version", "map_attribution", "map_max_native_zoom"}
    shared = settings.model_dump(include=set(UiConfigOut.model_fields) - own)
    if runtime.tiles is None:
        base_map = {"map_attribution": "", "map_max_native_zoom": URL_TILES_MAX_ZOOM}
    else:
        info = runtime.tiles.info
        shared["map_tile_url"] = LOCAL_TILE_URL
        base_map = {"map_attribution": info.attribution, "map_max_native_zoom": info.max_zoom}
    return UiConfigOut(version=__version__, **shared, **base_map)
