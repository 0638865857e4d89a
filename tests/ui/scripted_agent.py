"""A scripted agent: a real agent-link WebSocket client that says hello and sends the
telemetry it is told to, and if asked accepts every command. For screens whose subject is
the browser (link alarms, the fleet screen, the UI benchmark's fleet), not the agent; the
full system test uses ``skydrop-agent``."""

from __future__ import annotations

import asyncio
import contextlib
import math
import threading
from collections.abc import Coroutine
from dataclasses import dataclass, field
from typing import Any

import websockets
from websockets.asyncio.client import ClientConnection

from skydrop_contracts.enums import AgentState, GpsFix
from skydrop_contracts.geo import LocalProjection
from skydrop_contracts.link import (
    AGENT_LINK_PATH,
    PROTOCOL_VERSION,
    Command,
    CommandResult,
    Hello,
    Telemetry,
    encode,
    parse_gcs_message,
)
from tests.support.gcs_client import HOME


def circling(
    centre: LocalProjection,
    radius_m: float,
    phase_rad: float,
    t_s: float,
    seq: int,
    speed_m_s: float = 8.0,
    **fields: Any,
) -> Telemetry:
    """Telemetry of a vehicle flying a circle about ``centre`` at ``t_s``, 30 m up."""
    a = phase_rad + speed_m_s / radius_m * t_s
    lat, lon = centre.reproject(radius_m * math.cos(a), radius_m * math.sin(a))
    vn, ve = -speed_m_s * math.sin(a), speed_m_s * math.cos(a)
    values: dict[str, Any] = {
        "seq": seq,
        "state": AgentState.ENROUTE,
        "lat_deg": lat,
        "lon_deg": lon,
        "alt_amsl_m": centre.ref_alt_amsl_m + 30.0,
        "alt_rel_m": 30.0,
        "vel_n_m_s": vn,
        "vel_e_m_s": ve,
        "vel_d_m_s": 0.0,
        "yaw_rad": math.atan2(ve, vn),
        "heading_rad": math.atan2(ve, vn),
        "battery_v": 48.5,
        "battery_pct": 88.0,
        "gps_fix": GpsFix.FIX_3D,
        "gps_satellites": 14,
        "flight_mode": "MISSION",
        "armed": True,
        "in_air": True,
        "range_m": None,
        "autopilot_connected": True,
        "gcs_link_latency_ms": 12.0,
    }
    values.update(fields)
    return Telemetry(**values)


@dataclass
class ScriptedAgent:
    gcs_url: str
    token: str
    #: Answer every command with success (a start then stays under way); else ignore them.
    accept_commands: bool = False
    ws: ClientConnection | None = None
    seq: int = 0
    _reader: asyncio.Task[None] | None = field(default=None, repr=False)

    async def connect(self, state: AgentState = AgentState.IDLE) -> None:
        url = self.gcs_url.replace("http://", "ws://") + AGENT_LINK_PATH
        self.ws = await websockets.connect(
            url, additional_headers={"Authorization": f"Bearer {self.token}"}
        )
        await self.ws.send(
            encode(Hello(protocol_version=PROTOCOL_VERSION, agent_version="scripted", state=state))
        )
        welcome = await self.ws.recv()
        assert '"welcome"' in str(welcome), welcome
        self._reader = asyncio.create_task(self._drain())

    async def _drain(self) -> None:
        assert self.ws
        with contextlib.suppress(websockets.ConnectionClosed):
            async for raw in self.ws:  # acks are not this agent's business
                if not self.accept_commands:
                    continue
                message = parse_gcs_message(raw)
                if isinstance(message, Command):
                    result = CommandResult(
                        command_id=message.command_id, ok=True, state=AgentState.ENROUTE
                    )
                    await self.ws.send(encode(result))

    async def send(self, telemetry: Telemetry) -> None:
        assert self.ws
        await self.ws.send(encode(telemetry))
        self.seq = telemetry.seq + 1

    async def close(self) -> None:
        if self._reader:
            self._reader.cancel()
        if self.ws:
            await self.ws.close()
            self.ws = None


class AgentThread:
    """A scripted agent on its own event loop, streaming 5 Hz telemetry while ``flying``:
    a circle of ``radius_m`` about ``centre`` (the home pad unless given) at ``speed_m_s``,
    with the fields in ``overrides``."""

    def __init__(
        self,
        gcs_url: str,
        token: str,
        centre: LocalProjection | None = None,
        radius_m: float = 40.0,
        speed_m_s: float = 8.0,
        accept_commands: bool = False,
    ) -> None:
        self.loop = asyncio.new_event_loop()
        self.thread = threading.Thread(target=self.loop.run_forever, daemon=True)
        self.thread.start()
        self.agent = ScriptedAgent(gcs_url, token, accept_commands=accept_commands)
        self.centre = centre or LocalProjection(HOME["lat"], HOME["lon"], HOME["alt_amsl"])
        self.radius_m = radius_m
        self.speed_m_s = speed_m_s
        self.overrides: dict[str, Any] = {}
        self._task: asyncio.Future[None] | None = None

    def run(self, coro: Coroutine[Any, Any, Any]) -> Any:
        return asyncio.run_coroutine_threadsafe(coro, self.loop).result(15)

    async def _stream(self) -> None:
        t = 0.0
        while True:
            await self.agent.send(
                circling(
                    self.centre,
                    self.radius_m,
                    0.0,
                    t,
                    self.agent.seq,
                    speed_m_s=self.speed_m_s,
                    **self.overrides,
                )
            )
            t += 0.2
            await asyncio.sleep(0.2)

    def fly(self) -> None:
        self.run(self.agent.connect(AgentState.ENROUTE))

        async def start() -> None:
            self._task = asyncio.ensure_future(self._stream())

        self.run(start())

    def drop_link(self) -> None:
        async def stop() -> None:
            if self._task:
                self._task.cancel()
            await self.agent.close()

        self.run(stop())

    def close(self) -> None:
        self.drop_link()
        self.loop.call_soon_threadsafe(self.loop.stop)
        self.thread.join(5)
