"""A fleet of scripted agents flying circles: the telemetry source of the UI benchmark.

Each is a real agent-link WebSocket into the GCS (tests/ui/scripted_agent.py). What is
measured is the browser, so the vehicles themselves are scripted.
"""

from __future__ import annotations

import asyncio
import threading
from collections.abc import Sequence
from dataclasses import dataclass

from skydrop_contracts.enums import AgentState
from skydrop_contracts.geo import LocalProjection
from tests.ui.scripted_agent import ScriptedAgent, circling


@dataclass(frozen=True)
class Craft:
    token: str
    centre_lat: float
    centre_lon: float
    ground_alt_amsl: float
    radius_m: float
    phase_rad: float


async def _fly(
    gcs_url: str, craft: Craft, rate_hz: float, stop: asyncio.Event, sent: list[int]
) -> None:
    agent = ScriptedAgent(gcs_url, craft.token)
    await agent.connect(AgentState.ENROUTE)
    centre = LocalProjection(craft.centre_lat, craft.centre_lon, craft.ground_alt_amsl)
    loop = asyncio.get_running_loop()
    t0 = loop.time()
    try:
        while not stop.is_set():
            await agent.send(
                circling(centre, craft.radius_m, craft.phase_rad, loop.time() - t0, agent.seq)
            )
            sent[0] += 1
            await asyncio.sleep(max(0.0, t0 + agent.seq / rate_hz - loop.time()))
    finally:
        await agent.close()


class Fleet:
    """Runs the agents on their own event loop thread, so a sync caller can drive Chromium."""

    def __init__(self, gcs_url: str, crafts: Sequence[Craft], rate_hz: float) -> None:
        self._url = gcs_url
        self._crafts = crafts
        self._rate = rate_hz
        self._loop = asyncio.new_event_loop()
        self._stop = asyncio.Event()
        self._thread = threading.Thread(target=self._run, name="ui-bench-fleet", daemon=True)
        self._error: BaseException | None = None
        self.sent = [0]

    def _run(self) -> None:
        asyncio.set_event_loop(self._loop)

        async def main() -> None:
            # Stagger the starts so the ticks of all vehicles spread over the period.
            async def one(i: int, c: Craft) -> None:
                await asyncio.sleep(i / (self._rate * len(self._crafts)))
                await _fly(self._url, c, self._rate, self._stop, self.sent)

            await asyncio.gather(*(one(i, c) for i, c in enumerate(self._crafts)))

        try:
            self._loop.run_until_complete(main())
        except BaseException as exc:  # reported to the caller in stop()
            self._error = exc

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._loop.call_soon_threadsafe(self._stop.set)
        self._thread.join(15)
        if self._error:
            raise RuntimeError(f"the fleet failed: {self._error!r}") from self._error
