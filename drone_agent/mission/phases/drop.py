"""On the roof: the go/no-go decision, then the release and its confirmation."""

from __future__ import annotations

from skydrop_contracts.enums import AgentState, EventKind

from ..checks import drop_decision
from ..machine import Trigger
from .base import Phase

#: PX4 disarms by itself a couple of seconds after touchdown (COM_DISARM_LAND); wait for it.
DISARM_WAIT_S = 6.0


class LandedPhase(Phase):
    """Wait until disarmed, then decide: release (go) or take the parcel home (no-go)."""

    state = AgentState.LANDED

    async def activate(self, resuming: bool) -> Trigger | None:
        self.ctx.release_control()
        return None

    async def update(self) -> Trigger | None:
        st = self.ctx.vehicle.state()
        if st.armed and self.elapsed_s() < DISARM_WAIT_S:
            return None
        if st.armed:
            result = await self.ctx.vehicle.disarm()
            if not result.ok:
                return await self.failed("disarm on the roof", result)
        delivery = self.ctx.require_delivery()
        marker = self.ctx.landing_target or delivery.destination
        decision = drop_decision(
            st,
            delivery,
            marker,
            self.ctx.settings,
            self.ctx.gcs_link_down_s(),
            self.ctx.notes.touchdown_error_m,
        )
        summary = "go" if decision.go else "no-go: " + "; ".join(decision.failed())
        await self.ctx.emit(EventKind.DROP_DECISION, summary, **decision.as_body())
        return Trigger.DROP_GO if decision.go else Trigger.DROP_NO_GO


class ReleasingPhase(Phase):
    """Open the gripper; its acknowledgement and a camera snapshot confirm the delivery."""

    state = AgentState.RELEASING

    async def activate(self, resuming: bool) -> Trigger | None:
        instance = self.ctx.settings.drop.gripper_instance
        result = await self.ctx.vehicle.release_payload(instance)
        if not result.ok:
            await self.ctx.emit(
                EventKind.ERROR, f"parcel release failed: {result.message}", gripper_ack=False
            )
            return Trigger.RELEASE_FAILED
        self.ctx.parcel_released = True
        await self.ctx.emit(
            EventKind.PARCEL_RELEASED,
            "parcel released",
            gripper_ack=True,
            gripper_instance=instance,
        )
        snapshot_id = await self.ctx.take_snapshot("delivery_confirmation")
        await self.ctx.emit(
            EventKind.DELIVERY_CONFIRMED,
            "delivery confirmed by the gripper"
            + (" and a snapshot" if snapshot_id else " (no camera snapshot)"),
            gripper_ack=True,
            snapshot_id=snapshot_id,
        )
        return Trigger.RELEASED
