"""The control loop: runs the current phase, applies commands, fires transitions.

One asyncio task owns all mission state; assignments and commands reach it
through ``submit`` so nothing races a phase. Every transition is a
``STATE_CHANGED`` event and is persisted (``StateStore``), so an agent that
restarts mid-flight knows what it was doing: it finds the vehicle in the air,
holds, and reports.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import structlog
from pydantic import ValidationError

from skydrop_contracts.enums import AgentState, CommandAction, EventKind
from skydrop_contracts.link import AssignDelivery, Command, CommandResult, UpdateFence

from ..vehicle.base import VehicleState
from . import fence_update, machine
from .checks import preflight
from .context import Delivery, DeliveryNotes, HoldReason, MissionContext
from .machine import AIRBORNE, TERMINAL, IllegalTransition, Trigger
from .phases import PHASES, Phase
from .policies import FenceBreachPolicy, LinkLossPolicy
from .preparation import prepare

log = structlog.get_logger(__name__)

#: How long the agent waits at start for the autopilot before deciding what it found.
RESTORE_WAIT_S = 15.0


class StateStore(Protocol):
    """Persistence the controller needs (``outbox.Outbox`` implements it)."""

    async def save_mission_state(self, data: dict[str, Any]) -> None: ...
    async def load_mission_state(self) -> dict[str, Any] | None: ...
    async def command_result(self, command_id: str) -> CommandResult | None: ...
    async def record_command(self, result: CommandResult) -> None: ...


EventSink = Callable[[EventKind, AgentState, int | None, str, dict[str, Any]], Awaitable[None]]


@dataclass
class _Request:
    message: AssignDelivery | UpdateFence | Command
    done: asyncio.Future[CommandResult | None] = field(
        default_factory=lambda: asyncio.get_running_loop().create_future()
    )


class Controller:
    def __init__(self, ctx: MissionContext, store: StateStore, sink: EventSink) -> None:
        self.ctx = ctx
        self._store = store
        self._sink = sink
        self.state = AgentState.IDLE
        self.held_from: AgentState | None = None
        self._phase: Phase = PHASES[AgentState.IDLE](ctx)
        self._inbox: asyncio.Queue[_Request] = asyncio.Queue()
        self._link_loss = LinkLossPolicy()
        self._fence_breach = FenceBreachPolicy()
        self._loaded = False
        self._was_flying = False
        ctx.emit = self._emit  # phases emit through the controller, which stamps state and delivery

    # ----------------------------------------------------------------- inputs

    async def submit(self, message: AssignDelivery | UpdateFence | Command) -> CommandResult | None:
        """Queue an assignment, a fence update or a command; returns the command's result once
        applied."""
        request = _Request(message)
        await self._inbox.put(request)
        return await request.done

    @property
    def delivery_id(self) -> int | None:
        return self.ctx.delivery.id if self.ctx.delivery else None

    # ----------------------------------------------------------------- loop

    async def run(self) -> None:
        await self._restore()
        loop = asyncio.get_running_loop()
        next_step = loop.time()
        while True:
            timeout = max(0.0, next_step - loop.time())
            try:
                async with asyncio.timeout(timeout):
                    request = await self._inbox.get()
            except TimeoutError:
                request = None
            if request is not None:
                await self._serve(request)
                continue
            next_step = loop.time() + 1.0 / self._phase.rate_hz()
            try:
                await self.step()
            # A bug in a phase must not kill the loop that holds the vehicle.
            except Exception as exc:
                log.exception("phase step failed", state=self.state)
                await self._emit(EventKind.ERROR, f"internal error in {self.state}: {exc!r}")
                with contextlib.suppress(IllegalTransition):
                    await self.transition(Trigger.FAULT)

    async def step(self) -> None:
        """One control step: the fence policy, yield to outside mode changes, the link-loss
        policy, then the phase's update."""
        if (trigger := await self._fence_breach.trigger(self.ctx, self.state)) is not None:
            await self.transition(trigger, reason="geofence")
            return
        external = self.ctx.external_mode()
        if external is not None:
            await self._emit(
                EventKind.EXTERNAL_MODE_CHANGE,
                f"flight mode changed to {external} by someone else: the agent yields",
                flight_mode=external.value,
                expected=sorted(m.value for m in self.ctx.expected_modes),
            )
            self.ctx.notes.hold_reason = HoldReason.EXTERNAL
            if self.state is AgentState.HOLD:
                self.ctx.release_control()
                return
            await self.transition(Trigger.EXTERNAL)
            return
        if (trigger := await self._link_loss.trigger(self.ctx, self.state)) is not None:
            await self.transition(trigger, reason="gcs_link_loss")
            return
        trigger = await self._phase.update()
        if trigger is not None:
            await self.transition(trigger)

    async def transition(
        self, trigger: Trigger, *, resuming_to: AgentState | None = None, **body: Any
    ) -> None:
        """Leave the current phase for the machine's next state (or ``resuming_to``)."""
        target = resuming_to if resuming_to is not None else machine.next_state(self.state, trigger)
        previous = self.state
        await self._phase.deactivate()
        if target is AgentState.HOLD and previous is not AgentState.HOLD:
            self.held_from = previous
        self.state = target
        await self._emit(
            EventKind.STATE_CHANGED,
            f"{previous} → {target} ({trigger})",
            **{"from": previous.value, "to": target.value, "trigger": trigger.value},
            parcel_released=self.ctx.parcel_released,
            **body,
        )
        self._phase = PHASES[target](self.ctx)
        await self._persist()
        follow = await self._phase.activate(resuming=resuming_to is not None)
        if follow is not None:
            await self.transition(follow)

    # ----------------------------------------------------------------- requests

    async def _serve(self, request: _Request) -> None:
        try:
            if isinstance(request.message, AssignDelivery):
                await self._assign(request.message)
                result = None
            elif isinstance(request.message, UpdateFence):
                await self._update_fence(request.message)
                result = None
            else:
                result = await self._command(request.message)
        except Exception as exc:  # never leave the link waiting on a future that never resolves
            log.exception("request failed")
            result = (
                CommandResult(
                    command_id=request.message.command_id,
                    ok=False,
                    message=f"internal error: {exc!r}",
                    state=self.state,
                )
                if isinstance(request.message, Command)
                else None
            )
        if not request.done.done():
            request.done.set_result(result)

    async def _assign(self, msg: AssignDelivery) -> None:
        if (
            self.ctx.delivery is not None
            and msg.delivery_id == self.ctx.delivery.id
            and self.state not in TERMINAL
        ):
            log.info("assignment repeated", delivery_id=msg.delivery_id)
            return
        if not machine.allowed(self.state, Trigger.ASSIGNED):
            await self._emit(
                EventKind.WARNING,
                f"delivery {msg.delivery_id} refused: busy in {self.state} with delivery {self.delivery_id}",
                refused_delivery_id=msg.delivery_id,
            )
            return
        try:
            delivery = Delivery.plan(msg, self.ctx.settings)
        except (ValueError, ValidationError) as exc:
            await self._emit(
                EventKind.ERROR,
                f"delivery {msg.delivery_id} cannot be planned: {exc}",
                refused_delivery_id=msg.delivery_id,
            )
            return
        if self.state in TERMINAL:
            # The last delivery is over: the new one's events must not carry its end state.
            self.state = AgentState.IDLE
            self._phase = PHASES[AgentState.IDLE](self.ctx)
        self.ctx.delivery = delivery
        self.ctx.parcel_released = False
        self.ctx.landing_target = None
        self.ctx.notes = DeliveryNotes()
        self.held_from = None
        prepared = await prepare(self.ctx, delivery)
        if prepared.failed_step is not None:
            await self.transition(prepared.trigger, reason=prepared.failed_step)
        else:
            await self.transition(prepared.trigger)

    async def _update_fence(self, msg: UpdateFence) -> None:
        delivery = await fence_update.apply(self.ctx, self.state, msg)
        if delivery is not None:
            self.ctx.delivery = delivery
            await self._persist()  # the fence is the delivery's, across a restart too

    async def _command(self, cmd: Command) -> CommandResult:
        previous = await self._store.command_result(cmd.command_id)
        if previous is not None:
            return previous  # at most once: a resent command gets its first result
        placeholder = CommandResult(
            command_id=cmd.command_id,
            ok=False,
            message="interrupted while applying",
            state=self.state,
        )
        await self._store.record_command(placeholder)
        ok, message = await self._apply(cmd)
        result = CommandResult(command_id=cmd.command_id, ok=ok, message=message, state=self.state)
        await self._store.record_command(result)
        return result

    async def _apply(self, cmd: Command) -> tuple[bool, str]:
        if cmd.delivery_id is not None and cmd.delivery_id != self.delivery_id:
            return (
                False,
                f"command for delivery {cmd.delivery_id}, but this vehicle has delivery {self.delivery_id}",
            )
        action = cmd.action
        try:
            if action is CommandAction.RESUME:
                target = machine.resume_target(self.state, self.held_from)
                self.ctx.notes.hold_reason = None
                await self.transition(Trigger.RESUME, resuming_to=target, command_id=cmd.command_id)
                return True, f"resumed {target}"
            trigger = machine.COMMAND_TRIGGERS[action]
            if action is CommandAction.HOLD and self.state is AgentState.HOLD:
                if self.ctx.notes.hold_reason is HoldReason.EXTERNAL:
                    self.ctx.notes.hold_reason = HoldReason.COMMAND
                    await self._phase.activate(resuming=False)  # take control back and hold
                return True, "holding"
            if action is CommandAction.START:
                delivery = self.ctx.require_delivery() if self.state is AgentState.READY else None
                if delivery is not None:
                    decision = preflight(self.ctx.vehicle.state(), delivery, self.ctx.settings)
                    if not decision.go:
                        await self._emit(
                            EventKind.PREFLIGHT,
                            "pre-flight checks failed at start",
                            **decision.as_body(),
                        )
                        return False, "pre-flight checks failed: " + "; ".join(decision.failed())
            if action is CommandAction.HOLD:
                self.ctx.notes.hold_reason = HoldReason.COMMAND
            machine.next_state(self.state, trigger)  # raises before anything changes
            await self.transition(trigger, command_id=cmd.command_id)
            return True, f"now {self.state}"
        except IllegalTransition as exc:
            return False, str(exc)

    # ----------------------------------------------------------------- policies

    # ----------------------------------------------------------------- persistence

    async def _emit(self, kind: EventKind, message: str = "", **body: Any) -> None:
        await self._sink(kind, self.state, self.delivery_id, message, body)

    async def _persist(self) -> None:
        await self._store.save_mission_state(
            {
                "state": self.state.value,
                "held_from": self.held_from.value if self.held_from else None,
                "delivery": self.ctx.delivery.assignment.model_dump(mode="json")
                if self.ctx.delivery
                else None,
                "parcel_released": self.ctx.parcel_released,
                "notes": self.ctx.notes.saved(),
            }
        )

    async def load(self) -> None:
        """Read the saved mission state (before anything reports, so events carry the right delivery)."""
        saved = await self._store.load_mission_state()
        self._was_flying = saved is not None and saved.get("state") in {
            s.value for s in (*AIRBORNE, AgentState.HOLD)
        }
        if saved and saved.get("delivery"):
            try:
                self.ctx.delivery = Delivery.plan(
                    AssignDelivery.model_validate(saved["delivery"]), self.ctx.settings
                )
                self.state = AgentState(saved["state"])
                self.held_from = AgentState(saved["held_from"]) if saved.get("held_from") else None
            except (ValueError, ValidationError) as exc:
                log.warning("saved mission state unusable", error=str(exc))
                self.ctx.delivery, self.state = None, AgentState.IDLE
            self.ctx.parcel_released = bool(saved.get("parcel_released"))
            self.ctx.notes = DeliveryNotes.from_saved(saved.get("notes") or {})
        self._loaded = True

    async def _restore(self) -> None:
        if not self._loaded:
            await self.load()
        # When it may be in the air, the agent must know before it does anything: wait as long as it takes.
        vehicle_state = await self._wait_for_vehicle(None if self._was_flying else RESTORE_WAIT_S)
        self._phase = PHASES[self.state](self.ctx)
        in_air = vehicle_state is not None and vehicle_state.in_air
        if in_air and self.state in TERMINAL:
            await self._emit(
                EventKind.WARNING,
                f"agent restarted with the vehicle in the air after {self.state}: not commanding",
            )
        elif in_air:
            self.ctx.notes.hold_reason = HoldReason.RESTART
            await self._emit(
                EventKind.WARNING,
                f"agent restarted with the vehicle in the air (was {self.state}): holding",
            )
            if self.state is AgentState.HOLD:
                await self._phase.activate(resuming=False)  # hold again, keep what was held
                return
            if not machine.allowed(self.state, Trigger.RESTARTED_AIRBORNE):
                self.state = AgentState.IDLE
            await self.transition(Trigger.RESTARTED_AIRBORNE, reason="agent_restart")
        elif self.state in AIRBORNE or self.state is AgentState.HOLD:
            await self._emit(
                EventKind.WARNING, f"agent restarted: vehicle on the ground, was {self.state}"
            )
            await self.transition(Trigger.FAULT, reason="agent_restart")
        elif self.state is AgentState.READY and self.ctx.delivery is not None:
            # Re-plan and re-check: the vehicle may have changed meanwhile.
            self.state = AgentState.IDLE
            await self._assign(self.ctx.delivery.assignment)
        elif self.state is not AgentState.IDLE:
            await self._phase.activate(resuming=True)

    async def _wait_for_vehicle(self, timeout_s: float | None) -> VehicleState | None:
        loop = asyncio.get_running_loop()
        deadline = None if timeout_s is None else loop.time() + timeout_s
        while deadline is None or loop.time() < deadline:
            st = self.ctx.vehicle.state()
            if st.connected and st.position is not None and st.landed_known:
                return st
            await asyncio.sleep(0.1)
        return None
