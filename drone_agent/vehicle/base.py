"""The one adapter between the agent and an autopilot.

The state machine and its phases only see this interface: a cached
``VehicleState`` (refreshed by the adapter from the autopilot's streams) and
commands that return a ``Result`` instead of raising, so a refused command is
a value the phase can act on, never an exception that unwinds the control
loop. ``mavsdk.MavsdkVehicle`` implements it over MAVSDK; the unit
tests use a kinematic implementation of the same interface.
"""

from __future__ import annotations

import abc
from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum, StrEnum

from skydrop_contracts.enums import GpsFix
from skydrop_contracts.geo import GeoPoint, distance_m
from skydrop_contracts.link import FenceZone

from .obstacle_sensor import ObstacleScan


class FlightMode(StrEnum):
    """PX4 flight modes as MAVSDK names them (the names go on the wire in telemetry)."""

    UNKNOWN = "UNKNOWN"
    READY = "READY"
    TAKEOFF = "TAKEOFF"
    HOLD = "HOLD"
    MISSION = "MISSION"
    RETURN_TO_LAUNCH = "RETURN_TO_LAUNCH"
    LAND = "LAND"
    OFFBOARD = "OFFBOARD"
    FOLLOW_ME = "FOLLOW_ME"
    MANUAL = "MANUAL"
    ALTCTL = "ALTCTL"
    POSCTL = "POSCTL"
    ACRO = "ACRO"
    STABILIZED = "STABILIZED"
    RATTITUDE = "RATTITUDE"


class NavCommand(IntEnum):
    """MAVLink MAV_CMD values of the mission items the agent uploads."""

    WAYPOINT = 16
    TAKEOFF = 22


@dataclass(frozen=True, slots=True)
class MissionItem:
    """One mission item in the AMSL frame (MAV_FRAME_GLOBAL_INT): no altitude is relative."""

    command: NavCommand
    point: GeoPoint
    acceptance_radius_m: float = 1.0


@dataclass(frozen=True, slots=True)
class Result:
    ok: bool
    message: str = ""

    @classmethod
    def success(cls, message: str = "") -> Result:
        return cls(True, message)

    @classmethod
    def failure(cls, message: str) -> Result:
        return cls(False, message)


@dataclass(frozen=True, slots=True)
class VehicleState:
    """The latest known state of the vehicle; ``None`` means not reported yet."""

    connected: bool = False
    position: GeoPoint | None = None
    alt_rel_m: float | None = None
    home: GeoPoint | None = None
    vel_ned_m_s: tuple[float, float, float] | None = None
    attitude_rpy_rad: tuple[float, float, float] | None = None
    #: The autopilot's clock (s since boot) at the attitude sample: the vehicle's own time, which
    #: a simulator running faster than real time speeds up along with the vehicle.
    time_boot_s: float | None = None
    heading_rad: float | None = None
    battery_v: float | None = None
    battery_pct: float | None = None
    gps_fix: GpsFix | None = None
    gps_satellites: int | None = None
    flight_mode: FlightMode = FlightMode.UNKNOWN
    armed: bool = False
    #: PX4's own pre-arm checks pass (SYS_STATUS's prearm bit, MAVSDK's ``is_armable``).
    armable: bool | None = None
    in_air: bool = False
    landed_known: bool = False  # in_air has been reported at least once (it defaults to False)
    range_m: float | None = None
    mission_current: int = 0  # index of the item being flown; == mission_total when finished
    mission_total: int = 0
    #: Breaches the autopilot has reported since the agent connected, and the last one's words.
    fence_breaches: int = 0
    fence_breach_text: str = ""
    #: The latest OBSTACLE_DISTANCE of a proximity sensor; None: no sensor reported.
    obstacles: ObstacleScan | None = None

    def ground_speed_m_s(self) -> float | None:
        if self.vel_ned_m_s is None:
            return None
        north, east, _ = self.vel_ned_m_s
        return float((north * north + east * east) ** 0.5)


def home_within(home: GeoPoint, point: GeoPoint, tolerance_m: float) -> bool:
    """Whether a reported home is ``point``, horizontally and in altitude."""
    return (
        distance_m(home, point) <= tolerance_m
        and abs(home.alt_amsl - point.alt_amsl) <= tolerance_m
    )


class Vehicle(abc.ABC):
    """An autopilot the agent commands. Every command returns a ``Result``."""

    @abc.abstractmethod
    async def connect(self) -> Result:
        """Start talking to the autopilot; returns once it is discovered (or fails)."""

    @abc.abstractmethod
    async def close(self) -> None: ...

    @abc.abstractmethod
    def state(self) -> VehicleState:
        """The latest cached state (cheap; call it every control step)."""

    @abc.abstractmethod
    async def upload_mission(self, items: Sequence[MissionItem]) -> Result: ...

    @abc.abstractmethod
    async def upload_fence(self, zones: Sequence[FenceZone], breach_action: int) -> Result:
        """Make ``zones`` the autopilot's geofence (none: clear it) with PX4's ``GF_ACTION``;
        a fence it cannot take fails before anything is sent."""

    @abc.abstractmethod
    async def start_mission(self) -> Result:
        """Switch to mission mode and confirm the autopilot reports it (PX4 may refuse at first)."""

    @abc.abstractmethod
    async def arm(self) -> Result: ...

    @abc.abstractmethod
    async def disarm(self) -> Result: ...

    @abc.abstractmethod
    async def hold(self) -> Result:
        """Position hold where the vehicle is."""

    @abc.abstractmethod
    async def goto(self, point: GeoPoint, yaw_rad: float | None = None) -> Result:
        """Fly to a point (AMSL) and hold there."""

    @abc.abstractmethod
    async def land(self) -> Result:
        """Land where the vehicle is."""

    @abc.abstractmethod
    async def return_to_launch(self) -> Result: ...

    @abc.abstractmethod
    async def set_home(self, point: GeoPoint) -> Result:
        """Make ``point`` the autopilot's home (where its return to launch goes) and confirm that
        the home it reports is there. PX4 moves home to wherever it arms (and, disarmed, to where
        it stands) unless home was set this way, so the agent sets it back to base after arming
        at the destination."""

    @abc.abstractmethod
    async def start_offboard(self) -> Result:
        """Stream a zero velocity setpoint, then switch to offboard (PX4 needs setpoints first)."""

    @abc.abstractmethod
    async def set_velocity_ned(
        self, north_m_s: float, east_m_s: float, down_m_s: float, yaw_rad: float
    ) -> Result: ...

    @abc.abstractmethod
    async def stop_offboard(self) -> Result: ...

    @abc.abstractmethod
    async def release_payload(self, instance: int) -> Result:
        """Open the gripper; ``ok`` is the gripper's acknowledgement."""
