"""The safety policies the controller applies at every step, before the phase's own update:
a geofence breach PX4 announced, and a GCS link down too long before the drop.

Each reports its event and answers the trigger to fire (with the transition's ``reason``),
or None to let the step go on.
"""

from __future__ import annotations

from skydrop_contracts.enums import AgentState, EventKind

from . import machine
from .context import HoldReason, MissionContext
from .fence import breached_zones
from .machine import OUTBOUND, Trigger

#: PX4's GF_ACTION from which PX4 itself acts on a breach (2 hold, 3 return, 4 terminate, 5 land).
GF_ACTION_PX4_ACTS = 2


class FenceBreachPolicy:
    """Report a breach the autopilot announced; where PX4 acts on it the agent yields to
    PX4's mode, as to any outside mode change."""

    def __init__(self) -> None:
        self._seen: int | None = None

    async def trigger(self, ctx: MissionContext, state: AgentState) -> Trigger | None:
        st = ctx.vehicle.state()
        if self._seen is None or st.fence_breaches < self._seen:
            self._seen = st.fence_breaches  # a fresh connection counts from zero
            return None
        if st.fence_breaches == self._seen:
            return None
        self._seen = st.fence_breaches
        action = ctx.settings.fence.breach_action
        here = st.position
        fence = (ctx.delivery.assignment.fence if ctx.delivery else None) or []
        zones = [z.name for z in breached_zones(fence, here)] if here else []
        where = f" at {', '.join(zones)}" if zones else ""
        await ctx.emit(
            EventKind.GEOFENCE_BREACH,
            f"geofence breached{where} ({st.fence_breach_text}): PX4 GF_ACTION {action}",
            text=st.fence_breach_text,
            zones=zones,
            gf_action=action,
            flight_mode=st.flight_mode.value,
            lat_deg=here.lat if here else None,
            lon_deg=here.lon if here else None,
            alt_amsl_m=here.alt_amsl if here else None,
        )
        if action < GF_ACTION_PX4_ACTS or state is AgentState.HOLD:
            return None
        if not machine.allowed(state, Trigger.EXTERNAL):
            return None
        ctx.notes.hold_reason = HoldReason.EXTERNAL
        return Trigger.EXTERNAL


class LinkLossPolicy:
    """``link_loss.policy = "return_home"``: once per outage, a link down longer than
    ``return_after_s`` before the drop takes the parcel home."""

    def __init__(self) -> None:
        self._acted = False

    async def trigger(self, ctx: MissionContext, state: AgentState) -> Trigger | None:
        ll = ctx.settings.link_loss
        down = ctx.gcs_link_down_s()
        if down is None:
            self._acted = False
            return None
        if (
            ll.policy != "return_home"
            or self._acted
            or state not in OUTBOUND
            or down <= ll.return_after_s
        ):
            return None
        self._acted = True
        await ctx.emit(
            EventKind.GCS_LINK,
            f"GCS link down for {down:.0f} s before the drop: returning home with the parcel",
            connected=False,
            down_s=round(down, 1),
            action="return_home",
        )
        return Trigger.RETURN_HOME
