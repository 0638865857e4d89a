"""Live messages (``skydrop_contracts.live``) built from stored rows and published on the hub.

They go out batched, one hub message per tick (``hub/live.py``'s ``LiveBatcher``).
"""

from __future__ import annotations

from datetime import datetime

from skydrop_contracts.live import (
    LiveCommand,
    LiveDelivery,
    LiveEvent,
    LivePresence,
    LiveSnapshot,
    LiveTelemetry,
)

from ..hub.base import Hub
from ..hub.live import Item, LiveBatcher
from ..models import CameraSnapshot, CommandRecord, Delivery, DeliveryEvent, utc_now


def snapshot_url(snapshot_id: int) -> str:
    return f"/api/snapshots/{snapshot_id}.jpg"


class LivePublisher:
    """Publishes to browsers; the hub being down costs live updates, never a stored fact."""

    def __init__(self, hub: Hub, tick_s: float) -> None:
        self.batcher = LiveBatcher(hub, tick_s)

    async def _publish(self, kind: str, vehicle_id: int | None, text: str) -> None:
        self.batcher.add(Item(kind, vehicle_id, text))

    async def publish(
        self,
        message: LiveTelemetry
        | LivePresence
        | LiveEvent
        | LiveCommand
        | LiveDelivery
        | LiveSnapshot,
    ) -> None:
        await self._publish(message.type, message.vehicle_id, message.model_dump_json())

    async def telemetry(self, vehicle_id: int, received_at: datetime, raw: str) -> None:
        """The agent's telemetry frame, already validated, embedded as it came (no re-encoding)."""
        await self._publish(
            "telemetry",
            vehicle_id,
            f'{{"type":"telemetry","vehicle_id":{vehicle_id},'
            f'"received_at":"{received_at.isoformat()}","telemetry":{raw}}}',
        )

    async def presence(self, presence: LivePresence) -> None:
        await self.publish(presence)

    async def event(self, row: DeliveryEvent) -> None:
        await self.publish(
            LiveEvent(
                vehicle_id=row.vehicle_id,
                delivery_id=row.delivery_id,
                event_id=row.event_id,
                seq=row.seq,
                kind=row.kind,
                state=row.agent_state,
                message=row.message,
                body=row.body,
                ts=row.ts,
                received_at=row.received_at,
            )
        )

    async def command(self, row: CommandRecord) -> None:
        await self.publish(
            LiveCommand(
                command_id=str(row.command_id),
                vehicle_id=row.vehicle_id,
                delivery_id=row.delivery_id,
                action=row.action,
                status=row.status,
                message=row.result_message,
                created_at=row.issued_at,
                updated_at=row.answered_at or utc_now(),
            )
        )

    async def delivery(self, row: Delivery) -> None:
        await self.publish(
            LiveDelivery(
                delivery_id=row.id,
                vehicle_id=row.vehicle_id,
                status=row.status,
                parcel_id=row.parcel_id,
                parcel_status=row.parcel.status,
                agent_state=row.agent_state,
                updated_at=utc_now(),
            )
        )

    async def snapshot(self, row: CameraSnapshot) -> None:
        box = row.detection_box_px
        await self.publish(
            LiveSnapshot(
                snapshot_id=row.id,
                vehicle_id=row.vehicle_id,
                delivery_id=row.delivery_id,
                reason=row.reason,
                width=row.width,
                height=row.height,
                detection_box_px=(box[0], box[1], box[2], box[3]) if box else None,
                detection_score=row.detection_score,
                taken_at=row.taken_at,
                url=snapshot_url(row.id),
            )
        )
