"""One router per resource; ``api_router`` mounts them all under /api."""

from __future__ import annotations

from fastapi import APIRouter

from . import (
    audit,
    auth,
    config,
    deliveries,
    dispatch,
    fleet,
    health,
    parcels,
    route_files,
    snapshots,
    tiles,
    users,
    vehicles,
    zones,
)

api_router = APIRouter(prefix="/api")
for module in (
    health,
    config,
    auth,
    users,
    vehicles,
    fleet,
    parcels,
    deliveries,
    dispatch,
    route_files,
    audit,
    snapshots,
    zones,
    tiles,
):
    api_router.include_router(module.router)
