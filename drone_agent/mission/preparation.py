"""Getting an assigned delivery ready to fly: the pre-flight checks (giving a freshly booted
vehicle time to settle), home moved to the start point when only that is off, the fence, then
the outbound mission. Each step is an event; the first that fails refuses the delivery."""

from __future__ import annotations

import asyncio
from dataclasses import dataclass

from skydrop_contracts.enums import EventKind

from .checks import Decision, only_home_elsewhere, preflight, still_settling
from .context import Delivery, MissionContext
from .machine import Trigger


@dataclass(frozen=True, slots=True)
class Prepared:
    """How preparing ended: ``ASSIGNED``, or ``ASSIGN_FAILED`` with the step that failed."""

    trigger: Trigger
    failed_step: str | None = None


async def prepare(ctx: MissionContext, delivery: Delivery) -> Prepared:
    decision = await _preflight_settled(ctx, delivery)
    if only_home_elsewhere(decision):
        decision = await _home_to_start(ctx, delivery)
    await ctx.emit(
        EventKind.PREFLIGHT,
        "pre-flight checks passed"
        if decision.go
        else "pre-flight checks failed: " + "; ".join(decision.failed()),
        **decision.as_body(),
    )
    if not decision.go:
        return Prepared(Trigger.ASSIGN_FAILED, "preflight")
    # The fence first: a fence the vehicle cannot take refuses the delivery before its
    # mission replaces the one on board. No fence from the GCS clears the last delivery's.
    fence = delivery.assignment.fence or []
    result = await ctx.vehicle.upload_fence(fence, ctx.settings.fence.breach_action)
    if not result.ok:
        await ctx.emit(EventKind.ERROR, f"geofence upload failed: {result.message}")
        return Prepared(Trigger.ASSIGN_FAILED, "fence")
    result = await ctx.vehicle.upload_mission(delivery.outbound_items)
    if not result.ok:
        await ctx.emit(EventKind.ERROR, f"mission upload failed: {result.message}")
        return Prepared(Trigger.ASSIGN_FAILED, "upload")
    await ctx.emit(
        EventKind.MISSION_UPLOADED,
        "outbound mission uploaded",
        mission="M",
        items=len(delivery.outbound_items),
        fence_zones=len(fence),
        gf_action=ctx.settings.fence.breach_action,
    )
    return Prepared(Trigger.ASSIGNED)


async def _home_to_start(ctx: MissionContext, delivery: Delivery) -> Decision:
    """The vehicle is at dp_1 but PX4's home is not: make dp_1 home, then check again."""
    result = await ctx.vehicle.set_home(delivery.home)
    if not result.ok:
        await ctx.emit(EventKind.WARNING, f"home could not be set to dp_1: {result.message}")
    return preflight(ctx.vehicle.state(), delivery, ctx.settings)


async def _preflight_settled(ctx: MissionContext, delivery: Delivery) -> Decision:
    """Pre-flight checks, giving a freshly booted vehicle time to connect, get its fix and set home."""
    loop = asyncio.get_running_loop()
    deadline = loop.time() + ctx.settings.preflight.settle_s
    while True:
        state = ctx.vehicle.state()
        decision = preflight(state, delivery, ctx.settings)
        if decision.go or not still_settling(decision, state) or loop.time() >= deadline:
            return decision
        await asyncio.sleep(0.25)
