"""Route exchange (QGroundControl .plan, GeoJSON) and track export (CSV, GeoJSON)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Annotated, Any

from fastapi import APIRouter, Body, Query
from fastapi.responses import JSONResponse, Response

from skydrop_contracts.geo import GeoPoint

from ...errors import Invalid
from ...flightplan import geojson, qgc_plan
from ...flightplan.track_csv import track_csv
from ...flightplan.validation import RouteError, RouteLimits, check_shape, length_m
from ...models import Delivery
from ...schemas.deliveries import TrackPointOut
from ...schemas.routes import RouteCheckOut, RouteIn
from ...services import deliveries, vehicles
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


def _download(content: Any, filename: str, media_type: str) -> JSONResponse:
    return JSONResponse(
        content,
        media_type=media_type,
        headers={"Content-Disposition": f'attachment; filename="{filename}"'},
    )


def _read(parse: Callable[[Any], list[GeoPoint]], document: Any) -> list[GeoPoint]:
    try:
        return parse(document)
    except RouteError as exc:
        raise Invalid(exc.message, point_index=exc.index) from None


async def _check(
    session: SessionDep, settings: SettingsDep, points: Sequence[GeoPoint], vehicle_id: int | None
) -> RouteCheckOut:
    if vehicle_id is None:
        try:
            check_shape(points, RouteLimits.from_settings(settings))
        except RouteError as exc:
            raise Invalid(exc.message, point_index=exc.index) from None
        return RouteCheckOut(points=list(points), length_m=length_m(points))
    vehicle = await vehicles.get_vehicle(session, vehicle_id)
    estimate = deliveries.check_route_for(points, vehicle, settings)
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
    """Validate delivery points (and, with ``vehicle_id``, the round trip on that vehicle's battery)."""
    return await _check(session, settings, body.points, body.vehicle_id)


@router.post("/routes/import/plan", response_model=RouteCheckOut)
async def import_plan(
    document: FileBody,
    _user: UserDep,
    settings: SettingsDep,
    session: SessionDep,
    vehicle_id: VehicleQuery = None,
) -> RouteCheckOut:
    """Read delivery points from a QGroundControl ``.plan`` file (its JSON as the body)."""
    return await _check(session, settings, _read(qgc_plan.points_from_plan, document), vehicle_id)


@router.post("/routes/import/geojson", response_model=RouteCheckOut)
async def import_geojson(
    document: FileBody,
    _user: UserDep,
    settings: SettingsDep,
    session: SessionDep,
    vehicle_id: VehicleQuery = None,
) -> RouteCheckOut:
    """Read delivery points from a GeoJSON LineString with ``[lon, lat, alt AMSL]`` positions."""
    return await _check(session, settings, _read(geojson.points_from_geojson, document), vehicle_id)


@router.post("/routes/export/plan", response_class=JSONResponse)
async def export_plan(
    body: RouteIn, _user: UserDep, settings: SettingsDep, session: SessionDep
) -> JSONResponse:
    """Delivery points as a QGroundControl ``.plan`` file."""
    await _check(session, settings, body.points, body.vehicle_id)
    plan = qgc_plan.plan_from_points(
        body.points, cruise_speed_m_s=settings.vehicle_cruise_speed_m_s
    )
    return _download(plan, "route.plan", PLAN_MEDIA_TYPE)


@router.post("/routes/export/geojson", response_class=JSONResponse)
async def export_geojson(
    body: RouteIn, _user: UserDep, settings: SettingsDep, session: SessionDep
) -> JSONResponse:
    """Delivery points as GeoJSON."""
    checked = await _check(session, settings, body.points, body.vehicle_id)
    document = geojson.route_feature_collection(body.points, {"length_m": checked.length_m})
    return _download(document, "route.geojson", GEOJSON_MEDIA_TYPE)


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
        delivery.route(), cruise_speed_m_s=delivery.vehicle.cruise_speed_m_s
    )
    return _download(plan, f"delivery-{delivery.id}.plan", PLAN_MEDIA_TYPE)


@router.get("/deliveries/{delivery_id}/route.geojson", response_class=JSONResponse)
async def delivery_route_geojson(
    delivery_id: PathId, _user: UserDep, session: SessionDep
) -> JSONResponse:
    delivery = await deliveries.get_delivery(session, delivery_id)
    document = geojson.route_feature_collection(delivery.route(), _route_properties(delivery))
    return _download(document, f"delivery-{delivery.id}-route.geojson", GEOJSON_MEDIA_TYPE)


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
    return _download(document, f"delivery-{delivery.id}-track.geojson", GEOJSON_MEDIA_TYPE)
