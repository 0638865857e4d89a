"""Route exchange (QGroundControl .plan, GeoJSON) and track export (CSV, GeoJSON)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from datetime import datetime
from typing import Annotated, Any

from fastapi import APIRouter, Body, Query
from fastapi.responses import JSONResponse, Response

from skydrop_contracts.geo import GeoPoint

from ...airspace.fence_plan import fence_from_zones
from ...errors import Invalid
from ...flightplan import geojson, qgc_plan
from ...flightplan.track_csv import track_csv
from ...flightplan.validation import RouteError, RouteLimits, check_shape, length_m
from ...models import Delivery
from ...schemas.deliveries import TrackPointOut
from ...schemas.routes import RouteCheckOut, RouteIn
from ...schemas.zones import RoutePlanIn
from ...services import airspace, deliveries, vehicles, zones
from ..deps import SessionDep, SettingsDep, UserDep
from .params import ERRORS, PathId

router = APIRouter(tags=["routes"], responses=ERRORS)

FileBody = Annotated[dict[str, Any], Body(description="the file's JSON content")]
VehicleQuery = Annotated[
    int | None,
    Query(
        ge=1, le=2**31 - 1, description="also check the round trip against this vehicle's battery"
    ),
]
PLAN_MEDIA_TYPE = "application/json"
GEOJSON_MEDIA_TYPE = "application/geo+json"


def download(content: Any, filename: str, media_type: str) -> JSONResponse:
    return JSONResponse(
        content,
        media_type=media_type,
        headers={"Content-Disposition": f'attachment; filename="{filename}"'},
    )


def read_route(parse: Callable[[Any], list[GeoPoint]], document: Any) -> list[GeoPoint]:
    try:
        return parse(document)
    except RouteError as exc:
        raise Invalid(exc.message, point_index=exc.index) from None


async def check_points(
    session: SessionDep,
    settings: SettingsDep,
    points: Sequence[GeoPoint],
    vehicle_id: int | None,
    departure: datetime | None = None,
) -> RouteCheckOut:
    if vehicle_id is None:
        try:
            check_shape(points, RouteLimits.from_settings(settings))
        except RouteError as exc:
            raise Invalid(exc.message, point_index=exc.index) from None
        await airspace.check_route(
            session, settings, points, airspace.default_envelope(settings), departure
        )
        return RouteCheckOut(points=list(points), length_m=length_m(points))
    vehicle = await vehicles.get_vehicle(session, vehicle_id)
    estimate = deliveries.check_route_for(points, vehicle, settings)
    await airspace.check_route(session, settings, points, deliveries.envelope_of(vehicle, settings))
    return RouteCheckOut(
        points=list(points),
        length_m=estimate.length_m,
        round_trip_time_s=estimate.round_trip_time_s,
        usable_flight_time_s=deliveries.envelope_of(vehicle, settings).usable_time_s,
    )


@router.post("/routes/check", response_model=RouteCheckOut)
async def check_route(
    body: RouteIn, _user: UserDep, settings: SettingsDep, session: SessionDep
) -> RouteCheckOut:
    """Validate delivery points against the limits and the zones active now (and, with
    ``vehicle_id``, the round trip on that vehicle's battery).

    A leg that meets a zone is a 422 whose ``violations`` list every leg and zone.
    """
    return await check_points(session, settings, body.points, body.vehicle_id)


@router.post("/routes/plan", response_model=RouteCheckOut)
async def plan_route(
    body: RoutePlanIn, _user: UserDep, settings: SettingsDep, session: SessionDep
) -> RouteCheckOut:
    """The shortest route from the start to the destination at the cruise height that keeps the
    buffers clear of every zone and obstacle active while it can be flown, or a 422 saying why
    there is none. It climbs straight up from the start and descends straight onto the destination.
    """
    vehicle = (
        None if body.vehicle_id is None else await vehicles.get_vehicle(session, body.vehicle_id)
    )
    envelope = (
        airspace.default_envelope(settings)
        if vehicle is None
        else deliveries.envelope_of(vehicle, settings)
    )
    points = await airspace.plan(
        session,
        settings,
        body.start,
        body.destination,
        body.cruise_alt_amsl_m,
        envelope,
        body.departure,
    )
    return await check_points(session, settings, points, body.vehicle_id, body.departure)


@router.post("/routes/import/plan", response_model=RouteCheckOut)
async def import_plan(
    document: FileBody,
    _user: UserDep,
    settings: SettingsDep,
    session: SessionDep,
    vehicle_id: VehicleQuery = None,
) -> RouteCheckOut:
    """Read delivery points from a QGroundControl ``.plan`` file (its JSON as the body)."""
    return await check_points(
        session, settings, read_route(qgc_plan.points_from_plan, document), vehicle_id
    )


@router.post("/routes/import/geojson", response_model=RouteCheckOut)
async def import_geojson(
    document: FileBody,
    _user: UserDep,
    settings: SettingsDep,
    session: SessionDep,
    vehicle_id: VehicleQuery = None,
) -> RouteCheckOut:
    """Read delivery points from a GeoJSON LineString with ``[lon, lat, alt AMSL]`` positions."""
    return await check_points(
        session, settings, read_route(geojson.points_from_geojson, document), vehicle_id
    )


@router.post("/routes/export/plan", response_class=JSONResponse)
async def export_plan(
    body: RouteIn, _user: UserDep, settings: SettingsDep, session: SessionDep
) -> JSONResponse:
    """Delivery points as a QGroundControl ``.plan`` file."""
    await check_points(session, settings, body.points, body.vehicle_id)
    plan = qgc_plan.plan_from_points(
        body.points, cruise_speed_m_s=settings.vehicle_cruise_speed_m_s
    )
    return download(plan, "route.plan", PLAN_MEDIA_TYPE)


@router.post("/routes/export/geojson", response_class=JSONResponse)
async def export_geojson(
    body: RouteIn, _user: UserDep, settings: SettingsDep, session: SessionDep
) -> JSONResponse:
    """Delivery points as GeoJSON."""
    checked = await check_points(session, settings, body.points, body.vehicle_id)
    document = geojson.route_feature_collection(body.points, {"length_m": checked.length_m})
    return download(document, "route.geojson", GEOJSON_MEDIA_TYPE)


def _route_properties(delivery: Delivery) -> dict[str, Any]:
    return {
        "delivery_id": delivery.id,
        "parcel": delivery.parcel.tracking_code,
        "vehicle": delivery.vehicle.name,
        "length_m": delivery.route_length_m,
    }


@router.get("/deliveries/{delivery_id}/route.plan", response_class=JSONResponse)
async def delivery_route_plan(
    delivery_id: PathId, _user: UserDep, session: SessionDep
) -> JSONResponse:
    delivery = await deliveries.get_delivery(session, delivery_id)
    plan = qgc_plan.plan_from_points(
        delivery.route(),
        cruise_speed_m_s=delivery.vehicle.cruise_speed_m_s,
        fence=fence_from_zones(await zones.all_zones(session)),
    )
    return download(plan, f"delivery-{delivery.id}.plan", PLAN_MEDIA_TYPE)


@router.get("/deliveries/{delivery_id}/route.geojson", response_class=JSONResponse)
async def delivery_route_geojson(
    delivery_id: PathId, _user: UserDep, session: SessionDep
) -> JSONResponse:
    delivery = await deliveries.get_delivery(session, delivery_id)
    document = geojson.route_feature_collection(delivery.route(), _route_properties(delivery))
    return download(document, f"delivery-{delivery.id}-route.geojson", GEOJSON_MEDIA_TYPE)


async def _track(session: SessionDep, delivery_id: int) -> tuple[Delivery, list[TrackPointOut]]:
    delivery = await deliveries.get_delivery(session, delivery_id)
    rows = await deliveries.track_of(session, delivery.id)
    return delivery, [TrackPointOut.model_validate(row) for row in rows]


@router.get("/deliveries/{delivery_id}/track.csv", response_class=Response)
async def delivery_track_csv(delivery_id: PathId, _user: UserDep, session: SessionDep) -> Response:
    """The flown track, one row per stored sample (about 1 Hz)."""
    delivery, track = await _track(session, delivery_id)
    return Response(
        track_csv(track),
        media_type="text/csv",
        headers={"Content-Disposition": f'attachment; filename="delivery-{delivery.id}-track.csv"'},
    )


@router.get("/deliveries/{delivery_id}/track.geojson", response_class=JSONResponse)
async def delivery_track_geojson(
    delivery_id: PathId, _user: UserDep, session: SessionDep
) -> JSONResponse:
    delivery, track = await _track(session, delivery_id)
    document = geojson.track_feature_collection(track, _route_properties(delivery))
    return download(document, f"delivery-{delivery.id}-track.geojson", GEOJSON_MEDIA_TYPE)
