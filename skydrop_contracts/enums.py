"""Enumerations shared by the GCS, the agent and the UI (string values on the wire)."""

from __future__ import annotations

from enum import StrEnum


class Role(StrEnum):
    ADMIN = "admin"
    OPERATOR = "operator"
    VIEWER = "viewer"


class ParcelStatus(StrEnum):
    REGISTERED = "registered"
    ASSIGNED = "assigned"
    IN_FLIGHT = "in_flight"
    DELIVERED = "delivered"
    RETURNED = "returned"
    FAILED = "failed"
    CANCELLED = "cancelled"


class DeliveryStatus(StrEnum):
    """Coarse life of a delivery as the GCS stores it; the agent's fine state is ``AgentState``."""

    PLANNED = "planned"  # created, not started
    STARTING = "starting"  # start pressed; the GCS waits for the agent to accept and take off
    IN_FLIGHT = "in_flight"  # outbound, up to the parcel drop
    RETURNING = "returning"  # parcel dropped, flying home
    COMPLETED = "completed"  # back home, parcel delivered
    RETURNED = "returned"  # back home with the parcel (no-go at the drop, or recalled)
    ABORTED = "aborted"  # ended by an operator command (land now, abort)
    FAILED = "failed"  # ended by a fault
    CANCELLED = "cancelled"  # cancelled before it started


class VehicleStatus(StrEnum):
    OFFLINE = "offline"  # no agent link
    STALE = "stale"  # link up but telemetry late
    ONLINE = "online"


class CommandAction(StrEnum):
    START = "start"
    HOLD = "hold"
    RESUME = "resume"
    LAND = "land"
    RETURN_HOME = "return_home"
    ABORT = "abort"


class CommandStatus(StrEnum):
    PENDING = "pending"  # recorded; no result from the agent yet
    SUCCEEDED = "succeeded"
    FAILED = "failed"  # the agent tried and failed, or refused
    TIMED_OUT = "timed_out"  # no result within the command timeout


class AgentState(StrEnum):
    """The agent's delivery state machine (docs/architecture.md)."""

    IDLE = "idle"
    READY = "ready"
    TAKEOFF = "takeoff"
    ENROUTE = "enroute"
    APPROACH = "approach"
    PRECISION_LANDING = "precision_landing"
    POSITION_LANDING = "position_landing"
    LANDED = "landed"
    RELEASING = "releasing"
    RETURN_TAKEOFF = "return_takeoff"
    RETURNING = "returning"
    HOME_LANDING = "home_landing"
    COMPLETED = "completed"
    HOLD = "hold"
    EMERGENCY_LANDING = "emergency_landing"
    RETURN_HOME = "return_home"
    ABORTED = "aborted"
    FAILED = "failed"


#: Delivery statuses that are final: the GCS changes nothing of such a delivery again.
ENDED_DELIVERY_STATUSES = frozenset(
    {
        DeliveryStatus.COMPLETED,
        DeliveryStatus.RETURNED,
        DeliveryStatus.ABORTED,
        DeliveryStatus.FAILED,
        DeliveryStatus.CANCELLED,
    }
)
#: Agent states that end a delivery: nothing more happens in them.
TERMINAL_STATES = frozenset({AgentState.COMPLETED, AgentState.ABORTED, AgentState.FAILED})
#: Agent states in which the agent is flying the vehicle (or has it in the air). ``HOLD``
#: is kept apart: it pauses any of them, with the vehicle still in the air.
AIRBORNE_STATES = frozenset(
    {
        AgentState.TAKEOFF,
        AgentState.ENROUTE,
        AgentState.APPROACH,
        AgentState.PRECISION_LANDING,
        AgentState.POSITION_LANDING,
        AgentState.RETURN_TAKEOFF,
        AgentState.RETURNING,
        AgentState.HOME_LANDING,
        AgentState.EMERGENCY_LANDING,
        AgentState.RETURN_HOME,
    }
)


class EventKind(StrEnum):
    STATE_CHANGED = "state_changed"
    PREFLIGHT = "preflight"  # pre-flight check results
    MISSION_UPLOADED = "mission_uploaded"
    WAYPOINT_REACHED = "waypoint_reached"
    MARKER_DETECTED = "marker_detected"
    MARKER_LOST = "marker_lost"
    MARKER_REACQUIRED = "marker_reacquired"
    LANDING_ESTIMATE = "landing_estimate"  # marker position estimate during the descent
    LANDING_DECISION = "landing_decision"  # fallback, search, hold, climb to reacquire
    LANDED = "landed"
    DROP_DECISION = "drop_decision"  # go/no-go before the release
    PARCEL_RELEASED = "parcel_released"
    DELIVERY_CONFIRMED = "delivery_confirmed"  # gripper acknowledgement and snapshot
    LANDING_RESULT = "landing_result"  # landing figures of the vision landing
    EXTERNAL_MODE_CHANGE = "external_mode_change"  # someone else took control; the agent yields
    GEOFENCE_BREACH = "geofence_breach"  # PX4 reports the fence breached and acts (GF_ACTION)
    FENCE_UPDATED = "fence_updated"  # the agent uploaded a changed fence in flight
    AIRSPACE_CHANGED = "airspace_changed"  # raised by the GCS: a zone written now meets the route
    OBSTACLE_DETECTED = "obstacle_detected"  # something in the way ahead: the vehicle holds
    SEPARATION = "separation"  # raised by the GCS: a vehicle too close (body.lost), or clear again
    GCS_LINK = "gcs_link"  # GCS link lost / restored
    AUTOPILOT_LINK = "autopilot_link"  # autopilot link lost / restored
    WARNING = "warning"
    ERROR = "error"


class GpsFix(StrEnum):
    NONE = "none"
    FIX_2D = "2d"
    FIX_3D = "3d"
    DGPS = "dgps"
    RTK_FLOAT = "rtk_float"
    RTK_FIXED = "rtk_fixed"
