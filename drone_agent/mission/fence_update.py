"""A fence the GCS changed while the delivery is under way (``update_fence``), uploaded in flight.

PX4 takes a fence transfer while armed and its navigator loads it once the fence's id changes
(``mavlink_mission.cpp``, ``navigator/geofence.cpp``): from then on it checks the new areas,
except those home breaks or, flying, those the vehicle breaks where it is (PX4 drops them with a
critical text; the event names them). The delivery keeps the fence only once the autopilot took
it, so a breach names the zones PX4 checks and a restarted agent uploads it again with its state.
"""

from __future__ import annotations

import dataclasses

import structlog

from skydrop_contracts.enums import AgentState, EventKind
from skydrop_contracts.link import UpdateFence

from .context import Delivery, MissionContext
from .fence import not_loaded
from .machine import TERMINAL

log = structlog.get_logger(__name__)


async def apply(ctx: MissionContext, state: AgentState, msg: UpdateFence) -> Delivery | None:
    """Upload ``msg``'s fence for the delivery under way; the delivery with it, or None when
    nothing changed (another delivery's fence, the one it holds, or an upload that failed)."""
    delivery = ctx.delivery
    if delivery is None or delivery.id != msg.delivery_id or state in TERMINAL:
        holds = "no delivery" if delivery is None else f"delivery {delivery.id} ({state})"
        await ctx.emit(
            EventKind.WARNING,
            f"fence update for delivery {msg.delivery_id} ignored: this vehicle has {holds}",
            refused_delivery_id=msg.delivery_id,
            revision=msg.revision,
        )
        return None
    held = delivery.assignment.fence or []
    if msg.fence == held:
        log.info("fence update already held", delivery_id=msg.delivery_id, revision=msg.revision)
        return None
    action = ctx.settings.fence.breach_action
    result = await ctx.vehicle.upload_fence(msg.fence, action)
    if not result.ok:
        await ctx.emit(
            EventKind.WARNING,
            f"geofence update {msg.revision} not uploaded: {result.message}; the autopilot "
            f"keeps its fence of {len(held)} zone(s)",
            revision=msg.revision,
            fence_zones=len(msg.fence),
            kept_zones=len(held),
            gf_action=action,
        )
        return None
    st = ctx.vehicle.state()
    left_out = [z.name for z in not_loaded(msg.fence, st.home, st.position, st.in_air, action)]
    await ctx.emit(
        EventKind.FENCE_UPDATED,
        f"geofence updated: {len(msg.fence)} zone(s), GF_ACTION {action}",
        revision=msg.revision,
        fence_zones=len(msg.fence),
        zones=[z.name for z in msg.fence],
        gf_action=action,
        not_loaded=left_out,
    )
    if left_out:
        await ctx.emit(
            EventKind.WARNING,
            f"PX4 does not load {', '.join(left_out)}: the vehicle or home breaks it already",
            not_loaded=left_out,
        )
    return dataclasses.replace(
        delivery, assignment=delivery.assignment.model_copy(update={"fence": list(msg.fence)})
    )
