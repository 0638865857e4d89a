"""Airspace zones and known obstacles; import and export as QGroundControl fences and GeoJSON.

Every write that commits is then brought to the deliveries in flight (``fence_updates``).
"""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query, status
from fastapi.responses import JSONResponse, Response
from pydantic import AwareDatetime

from skydrop_contracts.geo import GeoPoint

from ...airspace import fence_plan, zone_geojson
from ...airspace.shapes import ZoneError, centre_of
from ...errors import Invalid
from ...flightplan import qgc_plan
from ...models import ZoneKind
from ...schemas.common import Page
from ...schemas.zones import ZoneImportOut, ZoneIn, ZoneOut
from ...services import fence_updates, zones
from ...services.audit import Actor
from ..deps import DispatcherDep, OperatorDep, SessionDep, SettingsDep, UserDep
from .params import ERRORS, PageDep, PathId
from .route_files import (
    GEOJSON_MEDIA_TYPE,
    PLAN_MEDIA_TYPE,
    FileBody,
    check_points,
    download,
    read_route,
)

router = APIRouter(prefix="/zones", tags=["zones"], responses=ERRORS)


@router.get("", response_model=Page[ZoneOut])
async def list_zones(
    _user: UserDep,
    session: SessionDep,
    page: PageDep,
    kind: Annotated[list[ZoneKind], Query(description="any of these kinds")] = [],  # noqa: B006
    active_from: Annotated[
        AwareDatetime | None, Query(description="active at some time from (ISO 8601 with zone)")
    ] = None,
    active_to: Annotated[
        AwareDatetime | None, Query(description="… until (ISO 8601 with zone)")
    ] = None,
) -> Page[ZoneOut]:
    """Zones and obstacles in the order they were added."""
    where = zones.ZoneFilter(kind=kind, active_from=active_from, active_to=active_to)
    rows, total = await zones.list_zones(session, where, page.limit, page.offset)
    items = [ZoneOut.model_validate(z) for z in rows]
    return Page(items=items, total=total, limit=page.limit, offset=page.offset)


@router.post("", response_model=ZoneOut, status_code=status.HTTP_201_CREATED)
async def create_zone(
    body: ZoneIn,
    user: OperatorDep,
    settings: SettingsDep,
    session: SessionDep,
    dispatcher: DispatcherDep,
) -> ZoneOut:
    """Add a keep-out zone, a keep-in area or a known obstacle."""
    actor = Actor.of(user)
    created = await zones.create_zones(session, actor, [zones.checked(body, settings)])
    await fence_updates.after_zone_write(session, settings, dispatcher, actor, created)
    return ZoneOut.model_validate(created[0])


@router.get("/export/plan", response_class=JSONResponse)
async def export_plan(_user: UserDep, settings: SettingsDep, session: SessionDep) -> JSONResponse:
    """Keep-in and keep-out zones as the fence of a QGroundControl ``.plan`` (no mission items)."""
    stored = await zones.all_zones(session)
    lat, lon = centre_of(stored[0].geometry) if stored else (0.0, 0.0)
    plan = qgc_plan.plan_with_fence(
        fence_plan.fence_from_zones(stored),
        GeoPoint(lat=lat, lon=lon, alt_amsl=0.0),
        settings.vehicle_cruise_speed_m_s,
    )
    return download(plan, "fence.plan", PLAN_MEDIA_TYPE)


@router.get("/export/geojson", response_class=JSONResponse)
async def export_geojson(_user: UserDep, session: SessionDep) -> JSONResponse:
    """Every zone and obstacle as a GeoJSON FeatureCollection."""
    document = zone_geojson.feature_collection(await zones.all_zones(session))
    return download(document, "zones.geojson", GEOJSON_MEDIA_TYPE)


@router.post("/import/plan", response_model=ZoneImportOut, status_code=status.HTTP_201_CREATED)
async def import_plan(
    document: FileBody,
    user: OperatorDep,
    settings: SettingsDep,
    session: SessionDep,
    dispatcher: DispatcherDep,
) -> ZoneImportOut:
    """Store a ``.plan``'s fence as zones; a mission in it comes back as delivery points (not stored)."""
    band = (settings.alt_amsl_min_m, settings.alt_amsl_max_m)
    try:
        items = fence_plan.zones_from_plan(document, *band)
    except ZoneError as exc:
        raise Invalid(exc.message) from None
    mission = document.get("mission")
    has_mission = isinstance(mission, dict) and bool(mission.get("items"))
    route = (
        await check_points(session, settings, read_route(qgc_plan.points_from_plan, document), None)
        if has_mission
        else None
    )
    actor = Actor.of(user)
    stored = await zones.import_zones(session, settings, actor, items, source="plan")
    await fence_updates.after_zone_write(session, settings, dispatcher, actor, stored)
    return ZoneImportOut(zones=[ZoneOut.model_validate(z) for z in stored], route=route)


@router.post("/import/geojson", response_model=ZoneImportOut, status_code=status.HTTP_201_CREATED)
async def import_geojson(
    document: FileBody,
    user: OperatorDep,
    settings: SettingsDep,
    session: SessionDep,
    dispatcher: DispatcherDep,
) -> ZoneImportOut:
    """Store GeoJSON features as zones or obstacles (see the API guide for the properties)."""
    try:
        items = zone_geojson.zones_from_geojson(
            document, settings.alt_amsl_min_m, settings.alt_amsl_max_m
        )
    except ZoneError as exc:
        raise Invalid(exc.message) from None
    actor = Actor.of(user)
    stored = await zones.import_zones(session, settings, actor, items, source="geojson")
    await fence_updates.after_zone_write(session, settings, dispatcher, actor, stored)
    return ZoneImportOut(zones=[ZoneOut.model_validate(z) for z in stored])


@router.get("/{zone_id}", response_model=ZoneOut)
async def get_zone(zone_id: PathId, _user: UserDep, session: SessionDep) -> ZoneOut:
    return ZoneOut.model_validate(await zones.get_zone(session, zone_id))


@router.put("/{zone_id}", response_model=ZoneOut)
async def replace_zone(
    zone_id: PathId,
    body: ZoneIn,
    user: OperatorDep,
    settings: SettingsDep,
    session: SessionDep,
    dispatcher: DispatcherDep,
) -> ZoneOut:
    """Change every field of a zone."""
    actor = Actor.of(user)
    zone = await zones.replace_zone(session, settings, actor, zone_id, body)
    await fence_updates.after_zone_write(session, settings, dispatcher, actor, [zone])
    return ZoneOut.model_validate(zone)


@router.delete("/{zone_id}", status_code=status.HTTP_204_NO_CONTENT, response_class=Response)
async def delete_zone(
    zone_id: PathId,
    user: OperatorDep,
    settings: SettingsDep,
    session: SessionDep,
    dispatcher: DispatcherDep,
) -> Response:
    actor = Actor.of(user)
    deleted = await zones.delete_zone(session, actor, zone_id)
    await fence_updates.after_zone_write(session, settings, dispatcher, actor, [deleted])
    return Response(status_code=status.HTTP_204_NO_CONTENT)
