"""What a phase can see and do: the vehicle, the delivery, settings, events.

The controller owns one ``MissionContext`` and hands it to every phase. A
phase changes the flight mode only through ``command_mode`` so the controller
knows which modes are the agent's own doing; any other mode is someone else
taking control (``external_mode``).
"""

from __future__ import annotations

import time
from collections.abc import Awaitable, Callable, Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any, Protocol

from skydrop_contracts.enums import EventKind
from skydrop_contracts.geo import GeoPoint
from skydrop_contracts.link import AssignDelivery

from ..config import AgentSettings
from ..vehicle.base import FlightMode, MissionItem, Result, Vehicle
from . import mapping
from .vision_landing import LandingRun, VisionLanding

#: How long after the agent's own mode command a different reported mode is not yet someone else's
#: (PX4 reports the mode in its 1 Hz heartbeat).
MODE_GRACE_S = 2.5


class EmitEvent(Protocol):
    async def __call__(self, kind: EventKind, message: str = "", **body: Any) -> None: ...


@dataclass(frozen=True)
class Delivery:
    """An assigned delivery with its two missions, as flown."""

    assignment: AssignDelivery
    outbound_items: tuple[MissionItem, ...]
    inbound_items: tuple[MissionItem, ...]

    @classmethod
    def plan(cls, assignment: AssignDelivery, settings: AgentSettings) -> Delivery:
        f = settings.flight
        kwargs = {
            "takeoff_height_m": f.takeoff_height_m,
            "approach_height_m": f.approach_height_m,
            "acceptance_radius_m": f.acceptance_radius_m,
            "waypoint_acceptance_radius_m": f.waypoint_acceptance_radius_m,
        }
        return cls(
            assignment=assignment,
            outbound_items=tuple(
                mapping.mission_items(mapping.outbound(assignment.points), **kwargs)
            ),
            inbound_items=tuple(
                mapping.mission_items(mapping.inbound(assignment.points), **kwargs)
            ),
        )

    @property
    def id(self) -> int:
        return self.assignment.delivery_id

    @property
    def home(self) -> GeoPoint:
        return self.assignment.points[0]

    @property
    def destination(self) -> GeoPoint:
        return self.assignment.points[-1]


class HoldReason(StrEnum):
    """Why the vehicle is in ``HOLD``: the agent commands a position hold for all but
    ``EXTERNAL``, where someone else (a pilot, a second GCS, a PX4 failsafe) set the mode and
    the agent yields until the operator decides."""

    COMMAND = "command"  # the operator's hold
    EXTERNAL = "external"
    RESTART = "restart"  # the agent restarted with the vehicle in the air
    OBSTACLE = "obstacle"


@dataclass
class DeliveryNotes:
    """What the phases of one delivery hand each other; saved with the mission state, so an
    agent restarted in flight carries on from it."""

    hold_reason: HoldReason | None = None
    #: The last mission item reported as reached (one ``WAYPOINT_REACHED`` each); -1: none yet.
    reached_item: int = -1
    #: The touchdown's miss as the landing measured it: the drop decision's "on the marker".
    touchdown_error_m: float | None = None

    def saved(self) -> dict[str, str | int | float]:
        """As the mission state stores it (the keys are the stored format: keep them)."""
        saved: dict[str, str | int | float] = {"reached": self.reached_item}
        if self.hold_reason is not None:
            saved["hold_reason"] = self.hold_reason.value
        if self.touchdown_error_m is not None:
            saved["touchdown_error_m"] = self.touchdown_error_m
        return saved

    @classmethod
    def from_saved(cls, saved: Mapping[str, Any]) -> DeliveryNotes:
        """Read back ``saved()``; what is missing or not understood keeps its default."""
        notes = cls()
        if saved.get("hold_reason") in HoldReason._value2member_map_:
            notes.hold_reason = HoldReason(saved["hold_reason"])
        reached = saved.get("reached")
        if isinstance(reached, int) and not isinstance(reached, bool):
            notes.reached_item = reached
        error = saved.get("touchdown_error_m")
        if isinstance(error, float):
            notes.touchdown_error_m = error
        return notes


async def _not_bound(kind: EventKind, message: str = "", **body: Any) -> None:
    raise RuntimeError("MissionContext.emit is bound by the Controller")


@dataclass
class MissionContext:
    vehicle: Vehicle
    settings: AgentSettings
    #: Seconds the GCS link has been down, or None while it is up.
    gcs_link_down_s: Callable[[], float | None]
    #: Takes a camera snapshot for the delivery confirmation; returns its message id or None.
    take_snapshot: Callable[[str], Awaitable[str | None]]
    #: The vision landing, None without a camera.
    vision: VisionLanding | None = None
    clock: Callable[[], float] = time.monotonic
    #: Records an event (stamped with the state and the delivery); bound by the Controller.
    emit: EmitEvent = _not_bound
    delivery: Delivery | None = None
    parcel_released: bool = False
    #: Latest estimate of where to land (vision estimate, else the point itself).
    landing_target: GeoPoint | None = None
    #: The vision landing attempt in progress (kept from APPROACH into PRECISION_LANDING).
    landing_run: LandingRun | None = None
    expected_modes: frozenset[FlightMode] = frozenset()
    mode_grace_until: float = 0.0
    notes: DeliveryNotes = field(default_factory=DeliveryNotes)

    def require_delivery(self) -> Delivery:
        if self.delivery is None:
            raise RuntimeError("no delivery assigned")
        return self.delivery

    async def command_mode(self, expect: frozenset[FlightMode], call: Awaitable[Result]) -> Result:
        """Run a mode-changing command, marking ``expect`` as the agent's own modes."""
        self.expected_modes = expect
        self.mode_grace_until = self.clock() + MODE_GRACE_S
        result = await call
        self.mode_grace_until = self.clock() + MODE_GRACE_S
        return result

    def release_control(self) -> None:
        """The agent commands nothing now: no mode is unexpected."""
        self.expected_modes = frozenset()

    def external_mode(self) -> FlightMode | None:
        """The flight mode if someone else set it, else None."""
        st = self.vehicle.state()
        if not self.expected_modes or not st.armed or self.clock() < self.mode_grace_until:
            return None
        if st.flight_mode is FlightMode.UNKNOWN or st.flight_mode in self.expected_modes:
            return None
        return st.flight_mode
