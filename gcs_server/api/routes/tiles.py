"""The base map's raster tiles from the local MBTiles file, at the XYZ URL the UI's map uses."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Path
from fastapi.responses import Response

from ...errors import NotFound
from ..deps import RuntimeDep, UserDep
from .params import ERRORS

router = APIRouter(prefix="/tiles", tags=["map"], responses=ERRORS)

TileIndex = Annotated[int, Path(ge=0, le=2**30)]


@router.get("/{z}/{x}/{y}", response_class=Response)
async def get_tile(
    z: Annotated[int, Path(ge=0, le=30)],
    x: TileIndex,
    y: TileIndex,
    _user: UserDep,
    runtime: RuntimeDep,
) -> Response:
    """One tile (XYZ numbering, as Leaflet and OpenStreetMap count), or 404 where there is none."""
    if runtime.tiles is None:
        raise NotFound("no base map file is configured (map_mbtiles_path)")
    data = await runtime.tiles.tile(z, x, y)
    if data is None:
        raise NotFound(f"the base map has no tile {z}/{x}/{y}")
    return Response(
        data,
        media_type=runtime.tiles.info.media_type,
        headers={"Cache-Control": "private, max-age=3600"},
    )
