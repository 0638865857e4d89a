"""The lifecycle every phase shares (as PX4's flight tasks and MAVSDK's plugins do).

``activate`` runs once on entry (``resuming`` is true when ``resume`` returns
to a held phase), ``update`` every control step, ``deactivate`` on exit. Each
may return a ``Trigger`` for the machine; ``None`` means stay.
"""

from __future__ import annotations

from typing import ClassVar

from skydrop_contracts.enums import AgentState, EventKind
from skydrop_contracts.geo import GeoPoint

from ...vehicle.base import Result, VehicleState
from ..context import MissionContext
from ..machine import Trigger


class Phase:
    state: ClassVar[AgentState]

    def __init__(self, ctx: MissionContext) -> None:
        self.ctx = ctx
        self.entered_at = ctx.clock()

    async def activate(self, resuming: bool) -> Trigger | None:
        return None

    async def update(self) -> Trigger | None:
        return None

    async def deactivate(self) -> None:
        return None

    # ---------------------------------------------------------------- helpers for phases

    def rate_hz(self) -> float:
        """How often the controller runs ``update``."""
        return self.ctx.settings.flight.control_rate_hz

    def elapsed_s(self) -> float:
        return self.ctx.clock() - self.entered_at

    def timed_out(self) -> bool:
        return self.elapsed_s() > self.ctx.settings.flight.phase_timeout_s

    async def failed(self, what: str, result: Result) -> Trigger:
        """Report a refused command and fault the delivery."""
        await self.ctx.emit(EventKind.ERROR, f"{what} failed: {result.message}", step=what)
        return Trigger.FAULT


class TouchdownWatch:
    """Confirms a touchdown: on the ground (not in air) for ``confirm_s`` in a row.

    ``position`` is the mean of the positions reported meanwhile: the vehicle stands
    still, so the mean is where it landed, with the position noise averaged out.
    """

    def __init__(self, confirm_s: float = 1.0) -> None:
        self.confirm_s = confirm_s
        self._since: float | None = None
        self._fixes: list[GeoPoint] = []

    def landed(self, state: VehicleState, now: float) -> bool:
        if state.in_air:
            self._since = None
            self._fixes.clear()
            return False
        if self._since is None:
            self._since = now
        if state.position is not None:
            self._fixes.append(state.position)
        return now - self._since >= self.confirm_s

    @property
    def position(self) -> GeoPoint | None:
        if not self._fixes:
            return None
        n = len(self._fixes)
        return GeoPoint(
            lat=sum(p.lat for p in self._fixes) / n,
            lon=sum(p.lon for p in self._fixes) / n,
            alt_amsl=sum(p.alt_amsl for p in self._fixes) / n,
        )
