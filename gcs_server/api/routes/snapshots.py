"""Camera snapshots: fetch one as JPEG, or ask a vehicle's agent for a new one."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Response, status
from pydantic import BaseModel

from skydrop_contracts.enums import VehicleStatus

from ...errors import Conflict, NotFound
from ...link.registry import LinkControl
from ...models import CameraSnapshot
from ...services import agent_events, vehicles
from ...services.deliveries import active_delivery_of
from ..deps import OperatorDep, RuntimeDep, SessionDep, UserDep
from .params import ERRORS, PathId

router = APIRouter(tags=["snapshots"], responses=ERRORS)

_JPEG: dict[int | str, dict[str, Any]] = {
    200: {"content": {"image/jpeg": {}}, "description": "the JPEG, detection drawn"}
}


class SnapshotRequested(BaseModel):
    vehicle_id: int
    delivery_id: int | None
    detail: str


def _jpeg(snapshot: CameraSnapshot, cache: str) -> Response:
    return Response(
        snapshot.jpeg,
        media_type="image/jpeg",
        headers={
            "Cache-Control": cache,
            "X-Snapshot-Id": str(snapshot.id),
            "X-Snapshot-Reason": snapshot.reason,
            "X-Snapshot-Taken-At": snapshot.taken_at.isoformat(),
        },
    )


@router.get("/snapshots/{snapshot_id}.jpg", response_class=Response, responses=_JPEG)
async def get_snapshot(snapshot_id: PathId, _user: UserDep, session: SessionDep) -> Response:
    """One stored snapshot (the ``url`` of a live ``snapshot`` message)."""
    snapshot = await session.get(CameraSnapshot, snapshot_id)
    if snapshot is None:
        raise NotFound(f"snapshot {snapshot_id} does not exist (a newer one may have replaced it)")
    return _jpeg(snapshot, "private, max-age=86400, immutable")


@router.get("/vehicles/{vehicle_id}/snapshot.jpg", response_class=Response, responses=_JPEG)
async def latest_of_vehicle(vehicle_id: PathId, _user: UserDep, session: SessionDep) -> Response:
    await vehicles.get_vehicle(session, vehicle_id)
    return _jpeg(await agent_events.latest_snapshot(session, vehicle_id=vehicle_id), "no-store")


@router.get("/deliveries/{delivery_id}/snapshot.jpg", response_class=Response, responses=_JPEG)
async def latest_of_delivery(delivery_id: PathId, _user: UserDep, session: SessionDep) -> Response:
    """The delivery's confirmation snapshot (taken after the drop), else its latest snapshot."""
    return _jpeg(await agent_events.latest_snapshot(session, delivery_id=delivery_id), "no-store")


@router.post(
    "/vehicles/{vehicle_id}/snapshot",
    response_model=SnapshotRequested,
    status_code=status.HTTP_202_ACCEPTED,
)
async def request_snapshot(
    vehicle_id: PathId, _operator: OperatorDep, session: SessionDep, runtime: RuntimeDep
) -> SnapshotRequested:
    """Ask the vehicle's agent for a snapshot; it arrives as a live ``snapshot`` message."""
    vehicle = await vehicles.get_vehicle(session, vehicle_id)
    link = runtime.link
    if link is None or (
        link.registry.get(vehicle_id) is None and vehicle.status is VehicleStatus.OFFLINE
    ):
        raise Conflict(f"vehicle {vehicle.name!r} is offline: its agent is not connected")
    delivery = await active_delivery_of(session, vehicle_id)
    delivery_id = delivery.id if delivery else None
    await link.registry.route(vehicle_id, LinkControl(kind="snapshot", delivery_id=delivery_id))
    return SnapshotRequested(
        vehicle_id=vehicle_id,
        delivery_id=delivery_id,
        detail="requested; watch the live stream for it",
    )
