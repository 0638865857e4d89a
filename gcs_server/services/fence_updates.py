"""Zones written while deliveries are in flight: each delivery's new fence, and an alarm where
its route now meets a zone of the write.

After a zone write commits (create, change, delete, import), every delivery under way whose
assignment went out (its ``fence`` is recorded) is looked at again:

* its route out and back from its start (only the return legs once it returns) against the
  zones active now, as ``airspace.check_route`` does at start; a violation of a zone the write
  added or changed is an ``airspace_changed`` event naming the zone, the leg and what PX4 does
  at the fence's edge (the GF_ACTION the agent reported uploading the fence with);
* its fence (``airspace.delivery_fence``, with the zones the route now flies into enforced);
  a fence unlike the recorded one is stored with the next ``fence_revision``, audited, and
  sent to the vehicle (``link.session`` sends a revision once per connection, so an agent not
  connected now gets it when it connects again, as pending commands do).

The alarm comes from the GCS, not from an agent: its ``seq`` is 0 and it moves no delivery on.
"""

from __future__ import annotations

from collections.abc import Sequence

import structlog
from sqlalchemy import inspect, select
from sqlalchemy.ext.asyncio import AsyncSession

from skydrop_contracts.enums import AgentState, DeliveryStatus, EventKind
from skydrop_contracts.link import FenceZone

from ..airspace.check import Violation
from ..config import Settings
from ..models import Delivery, DeliveryEvent, Zone, ZoneKind, utc_now
from . import airspace, audit
from .audit import Actor
from .deliveries import UNDER_WAY, envelope_of
from .dispatch import CommandDispatcher, FenceChange

log = structlog.get_logger(__name__)

#: What PX4 does at a fence's edge, by GF_ACTION (``drone_agent`` config ``fence.breach_action``).
GF_ACTIONS = {
    0: "does nothing",
    1: "only warns",
    2: "holds",
    3: "returns home",
    4: "terminates the flight (motors off)",
    5: "lands",
}


def fence_of(delivery: Delivery) -> list[FenceZone]:
    return [FenceZone.model_validate(z) for z in delivery.fence or []]


async def record_assigned(
    session: AsyncSession, delivery: Delivery, fence: list[FenceZone]
) -> None:
    """The fence an ``assign_delivery`` carries, as the one its vehicle now holds (committed)."""
    delivery.fence = [z.model_dump(mode="json") for z in fence]
    await session.commit()


async def outstanding(session: AsyncSession, vehicle_id: int) -> Sequence[Delivery]:
    """The vehicle's deliveries under way whose fence a zone write changed since the assignment."""
    query = select(Delivery).where(
        Delivery.vehicle_id == vehicle_id,
        Delivery.status.in_(UNDER_WAY),
        Delivery.fence_revision > 0,
    )
    return (await session.scalars(query)).all()


async def after_zone_write(
    session: AsyncSession,
    settings: Settings,
    dispatcher: CommandDispatcher,
    actor: Actor,
    written: Sequence[Zone],
) -> list[FenceChange]:
    """Bring the deliveries in flight up to a committed zone write (``written``: the zones it
    added, changed or deleted); the changes, committed and handed to ``dispatcher``."""
    query = select(Delivery).where(Delivery.status.in_(UNDER_WAY), Delivery.fence.is_not(None))
    changes = []
    deliveries = (await session.scalars(query.order_by(Delivery.id))).all()
    for delivery in deliveries:
        delivery_id = delivery.id
        try:
            change = await _refresh(session, settings, actor, delivery, written)
        except Exception:
            # The zone write is committed and stands; the deliveries are left as they were
            # (nothing half-changed) and the next zone write brings them up to date.
            log.exception("delivery_fence_refresh_failed", delivery_id=delivery_id)
            await session.rollback()
            for zone in written:  # the rollback expired them; the answer reads them
                if inspect(zone).persistent:
                    await session.refresh(zone)
            return []
        if change is not None:
            changes.append(change)
    if not changes:
        return []
    await session.commit()
    await dispatcher.fences_changed(changes)
    return changes


async def _refresh(
    session: AsyncSession,
    settings: Settings,
    actor: Actor,
    delivery: Delivery,
    written: Sequence[Zone],
) -> FenceChange | None:
    violations = await airspace.route_violations(
        session,
        settings,
        delivery.route(),
        envelope_of(delivery.vehicle, settings),
        delivery.started_at or utc_now(),
    )
    if delivery.status is DeliveryStatus.RETURNING:
        violations = [v for v in violations if v.direction == "return"]
    keep_in_written = {z.id for z in written if z.kind is ZoneKind.KEEP_IN}
    enforced = {v.zone_id for v in violations if v.zone_id is not None}
    if any(v.zone_id is None for v in violations):
        enforced |= keep_in_written  # a keep-in area the route now leaves is enforced too
    fence = await airspace.delivery_fence(session, settings, delivery, enforced)
    changed = fence != fence_of(delivery)
    if changed:
        delivery.fence = [z.model_dump(mode="json") for z in fence]
        delivery.fence_revision += 1
        audit.record(session, actor, "delivery.fence_update", "delivery", delivery.id,
                     vehicle_id=delivery.vehicle_id, revision=delivery.fence_revision,
                     zones=[z.name for z in fence], zone_ids=[z.id for z in written])  # fmt: skip
        log.info("delivery_fence_changed", delivery_id=delivery.id,
                 revision=delivery.fence_revision, zones=len(fence))  # fmt: skip
    written_ids = {z.id for z in written}
    alarmed = [
        v for v in violations if v.zone_id in written_ids or (v.zone_id is None and keep_in_written)
    ]
    alarm = None
    if alarmed:
        gf_action = await _gf_action(session, delivery.id)
        alarm = _alarm(delivery, alarmed, {z.name for z in fence}, gf_action)
        session.add(alarm)
        log.warning("airspace_changed", delivery_id=delivery.id, violations=len(alarmed))
    if not changed and alarm is None:
        return None
    return FenceChange(delivery=delivery, fence_changed=changed, alarm=alarm)


async def _gf_action(session: AsyncSession, delivery_id: int) -> int | None:
    """The GF_ACTION the agent last reported uploading this delivery's fence with."""
    bodies = await session.scalars(
        select(DeliveryEvent.body)
        .where(
            DeliveryEvent.delivery_id == delivery_id,
            DeliveryEvent.kind.in_([EventKind.MISSION_UPLOADED, EventKind.FENCE_UPDATED]),
        )
        .order_by(DeliveryEvent.ts.desc(), DeliveryEvent.id.desc())
        .limit(1)
    )
    body = bodies.first()
    value = body.get("gf_action") if isinstance(body, dict) else None
    return value if isinstance(value, int) and not isinstance(value, bool) else None


def _at_edge(gf_action: int | None) -> str:
    if gf_action is None:
        return "PX4 acts at the fence's edge as its GF_ACTION says"
    return (
        f"PX4 {GF_ACTIONS.get(gf_action, 'only warns')} at the fence's edge (GF_ACTION {gf_action})"
    )


def _alarm(
    delivery: Delivery, violations: list[Violation], on_board: set[str], gf_action: int | None
) -> DeliveryEvent:
    first = violations[0]
    more = f" (and {len(violations) - 1} more)" if len(violations) > 1 else ""
    fenced = first.zone_id is None or first.zone_name in on_board
    then = _at_edge(gf_action) if fenced else "it is not in the vehicle's fence: PX4 flies on"
    body: dict[str, object] = {
        "zone_id": first.zone_id,
        "zone_name": first.zone_name,
        "leg": first.leg,
        "direction": first.direction,
        "gf_action": gf_action,
        "in_fence": fenced,
        "fence_revision": delivery.fence_revision,
        "violations": [v.as_body() for v in violations],
    }
    return DeliveryEvent.of_gcs(
        delivery.vehicle_id,
        delivery.id,
        EventKind.AIRSPACE_CHANGED,
        delivery.agent_state or AgentState.IDLE,
        f"airspace changed in flight: {first.message}{more}; {then}",
        body,
        utc_now(),
    )
