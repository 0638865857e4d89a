"""The running agent: the vehicle, the GCS link, the outbox and the controller, wired together.

``Agent.run`` keeps four loops alive until cancelled: the autopilot connection
(retried until it answers), the GCS link (redialled), the mission controller,
and the telemetry/health reporter, which reports the two links separately
(``AUTOPILOT_LINK`` / ``GCS_LINK`` events; ``autopilot_connected`` and
``gcs_link_latency_ms`` in telemetry) so a GCS can tell "agent up, autopilot
gone" from "agent gone".
"""

from __future__ import annotations

import asyncio
import base64
import contextlib
from importlib import metadata
from typing import Any

import structlog

from skydrop_contracts.enums import AgentState, EventKind
from skydrop_contracts.link import (
    PROTOCOL_VERSION,
    AssignDelivery,
    Command,
    CommandResult,
    Hello,
    RequestSnapshot,
    Snapshot,
    Telemetry,
    UpdateFence,
)

from .config import AgentSettings
from .link import GcsLink
from .mission.context import MissionContext
from .mission.controller import Controller
from .mission.vision_landing import VisionLanding
from .outbox import Outbox
from .vehicle.base import Vehicle

log = structlog.get_logger(__name__)

AUTOPILOT_RETRY_S = 2.0


def agent_version() -> str:
    try:
        return metadata.version("skydrop")
    except metadata.PackageNotFoundError:
        return "0.0.0+source"


class Agent:
    def __init__(
        self,
        settings: AgentSettings,
        vehicle: Vehicle,
        outbox: Outbox,
        vision: VisionLanding | None = None,
    ) -> None:
        self.settings = settings
        self.vehicle = vehicle
        self.outbox = outbox
        self.vision = vision
        self.link = GcsLink(
            settings.gcs_url,
            settings.token.get_secret_value(),
            settings.link,
            outbox,
            handler=self,
        )
        self.ctx = MissionContext(
            vehicle=vehicle,
            settings=settings,
            gcs_link_down_s=self.link.down_for_s,
            take_snapshot=self._confirmation_snapshot,
            vision=vision,
        )
        self.controller = Controller(self.ctx, outbox, self._record_event)
        self._telemetry_seq = 0

    async def run(self) -> None:
        await self.controller.load()
        if self.vision is not None and self.vision.note:
            await self._emit(EventKind.WARNING, f"vision landing: {self.vision.note}")
        tasks = [
            asyncio.create_task(self._keep_autopilot(), name="autopilot"),
            asyncio.create_task(self.link.run(), name="gcs-link"),
            asyncio.create_task(self.controller.run(), name="controller"),
            asyncio.create_task(self._report(), name="telemetry"),
        ]
        try:
            done, _ = await asyncio.wait(tasks, return_when=asyncio.FIRST_EXCEPTION)
            for task in done:
                task.result()  # a loop that ends is a bug: surface it
        finally:
            for task in tasks:
                task.cancel()
            await asyncio.gather(*tasks, return_exceptions=True)

    # ----------------------------------------------------------------- events

    async def _record_event(
        self,
        kind: EventKind,
        state: AgentState,
        delivery_id: int | None,
        message: str,
        body: dict[str, Any],
    ) -> None:
        event = await self.outbox.add_event(kind, state, delivery_id, message, body)
        log.info(
            "event",
            seq=event.seq,
            kind=kind.value,
            state=state.value,
            delivery_id=delivery_id,
            message=message,
        )
        self.link.notify_outbox()

    async def _emit(self, kind: EventKind, message: str, **body: Any) -> None:
        await self._record_event(
            kind, self.controller.state, self.controller.delivery_id, message, body
        )

    # ----------------------------------------------------------------- LinkHandler

    async def hello(self) -> Hello:
        return Hello(
            protocol_version=PROTOCOL_VERSION,
            agent_version=agent_version(),
            state=self.controller.state,
            delivery_id=self.controller.delivery_id,
            applied_command_ids=await self.outbox.applied_command_ids(),
        )

    async def on_assign(self, message: AssignDelivery) -> None:
        await self.controller.submit(message)

    async def on_fence(self, message: UpdateFence) -> None:
        await self.controller.submit(message)

    async def on_command(self, message: Command) -> CommandResult:
        result = await self.controller.submit(message)
        assert result is not None
        log.info("command", action=message.action.value, ok=result.ok, message=result.message)
        return result

    async def on_snapshot_request(self, message: RequestSnapshot) -> Snapshot | None:
        return await self._snapshot("requested")

    async def on_link_change(self, up: bool, down_s: float | None) -> None:
        if up:
            await self._emit(
                EventKind.GCS_LINK,
                "GCS link up" if down_s is None else f"GCS link restored after {down_s:.1f} s",
                connected=True,
                down_s=None if down_s is None else round(down_s, 1),
            )
        else:
            await self._emit(EventKind.GCS_LINK, "GCS link lost", connected=False)

    # ----------------------------------------------------------------- snapshots

    async def _snapshot(self, reason: str) -> Snapshot | None:
        if self.vision is None:
            return None
        picture = await self.vision.picture(f"{self.controller.state} · {reason.replace('_', ' ')}")
        if picture is None:
            return None
        return Snapshot(
            delivery_id=self.controller.delivery_id,
            jpeg_base64=base64.b64encode(picture.jpeg).decode("ascii"),
            width=picture.width,
            height=picture.height,
            detection_box_px=picture.detection_box_px,
            detection_score=picture.detection_score,
            reason=reason,
        )

    async def _confirmation_snapshot(self, reason: str) -> str | None:
        """Store a snapshot in the outbox (it must reach the GCS even across a link loss); its id."""
        snapshot = await self._snapshot(reason)
        if snapshot is None:
            return None
        await self.outbox.add_snapshot(snapshot)
        self.link.notify_outbox()
        return snapshot.id

    # ----------------------------------------------------------------- loops

    async def _keep_autopilot(self) -> None:
        while True:
            result = await self.vehicle.connect()
            if result.ok:
                log.info("autopilot connected", url=self.settings.autopilot_url)
                return
            log.warning(
                "autopilot not reachable", url=self.settings.autopilot_url, error=result.message
            )
            await asyncio.sleep(AUTOPILOT_RETRY_S)

    async def _report(self) -> None:
        period = 1.0 / self.settings.telemetry.rate_hz
        autopilot_up: bool | None = None
        while True:
            st = self.vehicle.state()
            if st.connected != autopilot_up:
                if autopilot_up is not None or not st.connected:
                    await self._emit(
                        EventKind.AUTOPILOT_LINK,
                        "autopilot link up"
                        if st.connected
                        else (
                            "autopilot link lost" if autopilot_up else "autopilot not connected yet"
                        ),
                        connected=st.connected,
                    )
                autopilot_up = st.connected
            with contextlib.suppress(Exception):
                await self.link.send_telemetry(await self._telemetry())
            await asyncio.sleep(period)

    async def _telemetry(self) -> Telemetry:
        st = self.vehicle.state()
        self._telemetry_seq += 1
        pos = st.position
        vel = st.vel_ned_m_s or (None, None, None)
        att = st.attitude_rpy_rad or (None, None, None)
        return Telemetry(
            seq=self._telemetry_seq,
            delivery_id=self.controller.delivery_id,
            state=self.controller.state,
            lat_deg=pos.lat if pos else None,
            lon_deg=pos.lon if pos else None,
            alt_amsl_m=pos.alt_amsl if pos else None,
            alt_rel_m=st.alt_rel_m,
            vel_n_m_s=vel[0],
            vel_e_m_s=vel[1],
            vel_d_m_s=vel[2],
            roll_rad=att[0],
            pitch_rad=att[1],
            yaw_rad=att[2],
            heading_rad=st.heading_rad,
            battery_v=st.battery_v,
            battery_pct=None if st.battery_pct is None else max(0.0, min(100.0, st.battery_pct)),
            gps_fix=st.gps_fix,
            gps_satellites=st.gps_satellites,
            flight_mode=st.flight_mode.value,
            armed=st.armed,
            in_air=st.in_air,
            range_m=st.range_m,
            autopilot_connected=st.connected,
            gcs_link_latency_ms=self.link.latency_ms(),
            outbox_pending=await self.outbox.pending_count(),
            marker_estimate=self.ctx.landing_target
            if self.controller.state.value.endswith("landing")
            else None,
        )
