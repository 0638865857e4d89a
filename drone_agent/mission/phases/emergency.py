"""Operator and safety phases: hold, land now, return home; and the end states.

``HOLD`` has several causes (``ctx.notes.hold_reason``): an operator
``hold``, an obstacle ahead and an agent restart in the air command a position
hold; an external mode change (pilot, second GCS, PX4 failsafe) does not
command anything: the agent yields and waits for the operator.
"""

from __future__ import annotations

from skydrop_contracts.enums import AgentState, EventKind
from skydrop_contracts.geo import GeoPoint

from ...vehicle.base import FlightMode
from ..context import HoldReason
from ..machine import Trigger
from .base import Phase, TouchdownWatch
from .landing import HOLD_MODES, LAND_MODES, emit_landed

RTL_MODES = frozenset({FlightMode.RETURN_TO_LAUNCH, FlightMode.LAND})


class _UntilTouchdown(Phase):
    def landing_reference(self) -> GeoPoint | None:
        return None

    async def activate(self, resuming: bool) -> Trigger | None:
        self._touchdown = TouchdownWatch()
        return None

    async def update(self) -> Trigger | None:
        st = self.ctx.vehicle.state()
        if self._touchdown.landed(st, self.ctx.clock()):
            await emit_landed(self, self.landing_reference(), self._touchdown.position)
            return Trigger.TOUCHDOWN
        return None


class HoldPhase(_UntilTouchdown):
    state = AgentState.HOLD

    async def activate(self, resuming: bool) -> Trigger | None:
        await super().activate(resuming)
        if self.ctx.notes.hold_reason is HoldReason.EXTERNAL:
            self.ctx.release_control()
            return None
        result = await self.ctx.command_mode(HOLD_MODES, self.ctx.vehicle.hold())
        if not result.ok:
            await self.ctx.emit(EventKind.ERROR, f"position hold refused: {result.message}")
        return None


class EmergencyLandingPhase(_UntilTouchdown):
    """Land where it is; the delivery ends ABORTED on the ground."""

    state = AgentState.EMERGENCY_LANDING

    async def activate(self, resuming: bool) -> Trigger | None:
        await super().activate(resuming)
        result = await self.ctx.command_mode(LAND_MODES, self.ctx.vehicle.land())
        return None if result.ok else await self.failed("land now", result)


class ReturnHomePhase(_UntilTouchdown):
    """The autopilot's return to launch, down to the landing at home."""

    state = AgentState.RETURN_HOME

    def landing_reference(self) -> GeoPoint | None:
        return self.ctx.delivery.home if self.ctx.delivery else None

    async def activate(self, resuming: bool) -> Trigger | None:
        await super().activate(resuming)
        result = await self.ctx.command_mode(RTL_MODES, self.ctx.vehicle.return_to_launch())
        return None if result.ok else await self.failed("return to launch", result)


class _EndPhase(Phase):
    """End of a delivery: in the air, hand the vehicle to the autopilot's return to launch."""

    async def activate(self, resuming: bool) -> Trigger | None:
        self.ctx.release_control()
        if self.ctx.vehicle.state().in_air:
            result = await self.ctx.vehicle.return_to_launch()
            await self.ctx.emit(
                EventKind.WARNING if result.ok else EventKind.ERROR,
                "vehicle handed to the autopilot's return to launch"
                + ("" if result.ok else f", refused: {result.message}"),
            )
        return None


class AbortedPhase(_EndPhase):
    state = AgentState.ABORTED


class FailedPhase(_EndPhase):
    state = AgentState.FAILED


class CompletedPhase(Phase):
    state = AgentState.COMPLETED

    async def activate(self, resuming: bool) -> Trigger | None:
        self.ctx.release_control()
        return None


class IdlePhase(Phase):
    state = AgentState.IDLE


class ReadyPhase(Phase):
    """Mission uploaded, pre-flight passed: waiting for ``start``."""

    state = AgentState.READY
