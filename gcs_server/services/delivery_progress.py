"""Delivery and parcel status following the agent's events.

The agent's fine state (``AgentState``) maps onto the GCS's coarse statuses:

| agent                                   | delivery    | parcel                    |
|-----------------------------------------|-------------|---------------------------|
| idle, ready                             | (unchanged) | (unchanged)               |
| takeoff … releasing, hold, return_home, | in_flight   | in_flight                 |
| emergency_landing, return flight        |             |                           |
| event ``parcel_released``               | returning   | delivered                 |
| completed, parcel released              | completed   | delivered                 |
| completed, parcel on board (no-go,      | returned    | returned                  |
| recalled)                               |             |                           |
| aborted                                 | aborted     | delivered if released,    |
| failed                                  | failed      | else failed; registered   |
|                                         |             | again if it never left    |

Statuses only move forward (planned < starting < in_flight < returning <
terminal), so a late or replayed event never undoes a newer one, and a
terminal delivery ignores further events.
"""

from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime

from skydrop_contracts.enums import (
    AIRBORNE_STATES,
    ENDED_DELIVERY_STATUSES,
    AgentState,
    DeliveryStatus,
    EventKind,
    ParcelStatus,
)

from ..models import Delivery
from ..models.base import JsonDict

_RANK = {
    DeliveryStatus.PLANNED: 0,
    DeliveryStatus.STARTING: 1,
    DeliveryStatus.IN_FLIGHT: 2,
    DeliveryStatus.RETURNING: 3,
}
#: The vehicle is out on the delivery: in the air, holding, or down at the drop point.
_FLYING = AIRBORNE_STATES | {AgentState.HOLD, AgentState.LANDED, AgentState.RELEASING}


@dataclass(frozen=True, slots=True)
class Progress:
    delivery: DeliveryStatus
    parcel: ParcelStatus


def progress_after(
    delivery: DeliveryStatus, parcel: ParcelStatus, kind: EventKind, state: AgentState
) -> Progress | None:
    """The statuses after an event of ``kind`` reporting agent ``state``; None: no change."""
    if delivery in ENDED_DELIVERY_STATUSES:
        return None
    released = parcel is ParcelStatus.DELIVERED or kind is EventKind.PARCEL_RELEASED
    new: Progress | None
    if state is AgentState.COMPLETED:
        new = (
            Progress(DeliveryStatus.COMPLETED, ParcelStatus.DELIVERED)
            if released
            else Progress(DeliveryStatus.RETURNED, ParcelStatus.RETURNED)
        )
    elif state in (AgentState.ABORTED, AgentState.FAILED):
        ended = DeliveryStatus.ABORTED if state is AgentState.ABORTED else DeliveryStatus.FAILED
        new = Progress(ended, _parcel_after_end(parcel, released))
    elif released:
        new = Progress(DeliveryStatus.RETURNING, ParcelStatus.DELIVERED)
    elif state in _FLYING:
        new = Progress(DeliveryStatus.IN_FLIGHT, ParcelStatus.IN_FLIGHT)
    else:
        new = None
    if new is None or (new.delivery, new.parcel) == (delivery, parcel):
        return None
    if new.delivery not in ENDED_DELIVERY_STATUSES and _RANK[new.delivery] < _RANK[delivery]:
        return None
    return new


def _parcel_after_end(parcel: ParcelStatus, released: bool) -> ParcelStatus:
    if released:
        return ParcelStatus.DELIVERED
    if parcel is ParcelStatus.IN_FLIGHT:
        return ParcelStatus.FAILED  # it is wherever the vehicle came down: someone must fetch it
    return ParcelStatus.REGISTERED  # it never left the pad: free for another delivery


def apply_event(
    delivery: Delivery,
    kind: EventKind,
    state: AgentState,
    body: JsonDict,
    message: str,
    at: datetime,
) -> bool:
    """Update ``delivery`` (and its parcel) for a newly stored event; True if a status changed.

    ``landing_result`` events store their figures on the delivery; the horizontal
    landing error is their ``target_error_m``.
    """
    delivery.agent_state = state
    if kind is EventKind.LANDING_RESULT:
        delivery.landing_result = body
        error = body.get("target_error_m")
        if isinstance(error, int | float) and not isinstance(error, bool):
            delivery.landing_error_m = float(error)
    parcel = delivery.parcel
    progress = progress_after(delivery.status, parcel.status, kind, state)
    if progress is None:
        return False
    if progress.delivery is not delivery.status:
        delivery.status = progress.delivery
        if progress.delivery in ENDED_DELIVERY_STATUSES:
            delivery.ended_at = at
            delivery.result = (message or f"the agent reports {state.value}")[:1000]
    if progress.parcel is not parcel.status:
        parcel.status = progress.parcel
        parcel.status_changed_at = at
    return True
