"""A kinematic vehicle: a real implementation of ``drone_agent.vehicle.base.Vehicle``.

Not a mock: it flies. Modes behave as PX4's do for what the phases rely on
(mission items in order, hold where it is, land straight down and disarm,
return to launch and land, offboard velocity, a gripper), on a simple
point-mass moving at bounded speeds over a surface the test defines (ground
and a roof). Its clock is the test's clock, so a test can run it faster than
real time. ``refuse_mission_switches`` reproduces the PX4 habit of answering
the first switches to mission mode with success while staying put.
"""

from __future__ import annotations

import asyncio
import math
from collections.abc import Callable, Sequence
from dataclasses import replace

from drone_agent.vehicle.base import (
    FlightMode,
    MissionItem,
    NavCommand,
    Result,
    Vehicle,
    VehicleState,
)
from drone_agent.vehicle.obstacle_sensor import ObstacleScan
from skydrop_contracts.enums import GpsFix
from skydrop_contracts.geo import GeoPoint, LocalProjection
from skydrop_contracts.link import FenceZone

H_SPEED_M_S = 12.0
V_SPEED_M_S = 4.0
DISARM_AFTER_S = 0.5
#: The vehicle has no landing gear (its centre of mass touches the surface), so its range finder
#: sits this far above the centre of mass; the vision tests configure the lander to match.
RANGEFINDER_ABOVE_COM_M = 0.1


class FakeVehicle(Vehicle):
    def __init__(
        self,
        home: GeoPoint,
        clock: Callable[[], float],
        surface_alt: Callable[[float, float], float] | None = None,
        battery_pct: float = 95.0,
    ) -> None:
        self.proj = LocalProjection.at(home)
        self.clock = clock
        self.surface = surface_alt or (lambda n, e: home.alt_amsl)
        self.n, self.e, self.alt = 0.0, 0.0, home.alt_amsl
        self.home = home
        #: PX4's manual home (MAV_CMD_DO_SET_HOME with coordinates): arming no longer moves it.
        self.home_manual = False
        self.mode = FlightMode.HOLD
        self.armed = False
        self.in_air = False
        self.items: list[MissionItem] = []
        self.current = 0
        self.target: tuple[float, float, float] | None = None
        self.vel_cmd = (0.0, 0.0, 0.0)
        self.vel = (0.0, 0.0, 0.0)
        self.battery_pct = battery_pct
        self.connected = False
        self.refuse_mission_switches = 0
        #: PX4's COM_DISARM_PRFLT: the next this many mission starts find the vehicle disarmed
        #: (it was not in the air within 10 s of arming); PX4 takes the mode and stays on the
        #: ground.
        self.disarm_before_takeoff = 0
        #: Items PX4 would not accept (passed outside NAV_MC_ALT_RAD): each is flown past, on
        #: along its leg, until the mission is entered again (PX4 then issues it afresh).
        self.fly_past_items: list[int] = []
        self._flying_past: tuple[float, float] | None = None  # direction (north, east)
        self.gripper_fails = False
        self.gripper_released = False
        self.refuse: set[str] = set()
        self.calls: list[str] = []
        self.fence: list[FenceZone] = []
        self.gf_action: int | None = None
        self.fence_breaches = 0
        #: What a forward proximity sensor reports now (a test sets it); None: no sensor.
        self.obstacles: ObstacleScan | None = None
        #: PX4's land detector: on the pad this long before it says landed (offboard: seconds),
        #: while its position estimate moves by ``ground_drift_ne_m_s`` and the vehicle does not.
        self.land_detect_s = 0.0
        self.ground_drift_ne_m_s = (0.0, 0.0)
        self._contact_at: float | None = None
        self._landed_at: float | None = None
        self._last = clock()
        self._task: asyncio.Task[None] | None = None

    # ----------------------------------------------------------------- test controls

    def set_mode_externally(self, mode: FlightMode) -> None:
        """Someone else (a pilot, a second GCS, a failsafe) switches the mode."""
        self._enter(mode)

    def report_breach(self, mode: FlightMode | None) -> None:
        """PX4 says the fence is breached and its failsafe (if any) switches to ``mode``."""
        self.fence_breaches += 1
        if mode is not None:
            self._enter(mode)

    def place(self, point: GeoPoint, in_air: bool) -> None:
        self.n, self.e = self.proj.project(point.lat, point.lon)
        self.alt = point.alt_amsl
        self.in_air = in_air
        self.armed = in_air

    # ----------------------------------------------------------------- Vehicle

    async def connect(self) -> Result:
        self.connected = True
        self._last = self.clock()
        self._task = asyncio.create_task(self._run())
        return Result.success()

    async def close(self) -> None:
        if self._task:
            self._task.cancel()
        self.connected = False

    def state(self) -> VehicleState:
        lat, lon = self.proj.reproject(self.n, self.e)
        surface = self.surface(self.n, self.e)
        height = self.alt - surface
        return VehicleState(
            connected=self.connected,
            position=GeoPoint(lat=lat, lon=lon, alt_amsl=self.alt),
            alt_rel_m=self.alt - self.home.alt_amsl,
            home=self.home,
            vel_ned_m_s=self.vel,
            attitude_rpy_rad=(0.0, 0.0, 0.0),
            time_boot_s=self._last,  # the time of this state, as PX4 stamps its estimate
            heading_rad=0.0,
            battery_v=50.0,
            battery_pct=self.battery_pct,
            gps_fix=GpsFix.FIX_3D,
            gps_satellites=14,
            flight_mode=self.mode,
            armed=self.armed,
            armable=self.connected,
            in_air=self.in_air,
            landed_known=True,
            range_m=max(0.1, height + RANGEFINDER_ABOVE_COM_M) if height < 40 else None,
            mission_current=self.current,
            mission_total=len(self.items),
            fence_breaches=self.fence_breaches,
            fence_breach_text="Geofence: approaching or outside geofence"
            if self.fence_breaches
            else "",
            # A sensor streams all the time: the reading is always fresh.
            obstacles=replace(self.obstacles, received_s=self.clock()) if self.obstacles else None,
        )

    def _refused(self, name: str) -> Result | None:
        self.calls.append(name)
        if name in self.refuse:
            return Result.failure(f"{name} denied")
        return None

    async def upload_mission(self, items: Sequence[MissionItem]) -> Result:
        if r := self._refused("upload_mission"):
            return r
        self.items = list(items)
        self.current = 0
        return Result.success()

    async def upload_fence(self, zones: Sequence[FenceZone], breach_action: int) -> Result:
        if r := self._refused("upload_fence"):
            return r
        self.fence, self.gf_action = list(zones), breach_action
        return Result.success()

    async def start_mission(self) -> Result:
        if r := self._refused("start_mission"):
            return r
        if not self.items:
            return Result.failure("no mission")
        if self.refuse_mission_switches > 0:
            self.refuse_mission_switches -= 1
            return Result.success()  # PX4: "accepted", yet the mode does not change
        if self.disarm_before_takeoff > 0 and not self.in_air:
            self.disarm_before_takeoff -= 1
            self.armed = False
        self._enter(FlightMode.MISSION)
        if self._flying_past is not None:
            self._flying_past = None
            self.fly_past_items.remove(self.current)
        return Result.success()

    async def arm(self) -> Result:
        if r := self._refused("arm"):
            return r
        self.armed = True
        self._landed_at = None
        if not self.home_manual:  # PX4 sets home where it arms
            self.home = self.state().position or self.home
        return Result.success()

    async def disarm(self) -> Result:
        if r := self._refused("disarm"):
            return r
        if self.in_air:
            return Result.failure("in air")
        self.armed = False
        return Result.success()

    async def hold(self) -> Result:
        if r := self._refused("hold"):
            return r
        self._enter(FlightMode.HOLD)
        return Result.success()

    async def goto(self, point: GeoPoint, yaw_rad: float | None = None) -> Result:
        if r := self._refused("goto"):
            return r
        self._enter(FlightMode.HOLD)
        n, e = self.proj.project(point.lat, point.lon)
        self.target = (n, e, point.alt_amsl)
        return Result.success()

    async def land(self) -> Result:
        if r := self._refused("land"):
            return r
        self._enter(FlightMode.LAND)
        return Result.success()

    async def return_to_launch(self) -> Result:
        if r := self._refused("return_to_launch"):
            return r
        self._enter(FlightMode.RETURN_TO_LAUNCH)
        return Result.success()

    async def set_home(self, point: GeoPoint) -> Result:
        if r := self._refused("set_home"):
            return r
        self.home, self.home_manual = point, True
        return Result.success()

    async def start_offboard(self) -> Result:
        if r := self._refused("start_offboard"):
            return r
        self.vel_cmd = (0.0, 0.0, 0.0)
        self._enter(FlightMode.OFFBOARD)
        return Result.success()

    async def set_velocity_ned(
        self, north_m_s: float, east_m_s: float, down_m_s: float, yaw_rad: float
    ) -> Result:
        self.vel_cmd = (north_m_s, east_m_s, down_m_s)
        return Result.success()

    async def stop_offboard(self) -> Result:
        self._enter(FlightMode.HOLD)
        return Result.success()

    async def release_payload(self, instance: int) -> Result:
        if r := self._refused("release_payload"):
            return r
        if self.gripper_fails:
            return Result.failure("gripper: no acknowledgement")
        self.gripper_released = True
        return Result.success()

    # ----------------------------------------------------------------- kinematics

    def _enter(self, mode: FlightMode) -> None:
        self.mode = mode
        if mode is FlightMode.HOLD:
            self.target = (self.n, self.e, self.alt)

    async def _run(self) -> None:
        while True:
            await asyncio.sleep(0.005)
            now = self.clock()
            dt, self._last = now - self._last, now
            self.tick(dt)

    def tick(self, dt: float) -> None:
        if not self.armed:
            self.vel = (0.0, 0.0, 0.0)
            return
        goal = self._goal()
        if self.mode is FlightMode.OFFBOARD:
            vn, ve, vd = self.vel_cmd
            self._move_by(vn * dt, ve * dt, -vd * dt, dt)
        elif goal is not None:
            self._move_towards(goal, dt)
        self._contact(now=self.clock(), dt=dt)

    def _goal(self) -> tuple[float, float, float] | None:
        if self.mode is FlightMode.MISSION and self.items:
            index = min(self.current, len(self.items) - 1)
            item = self.items[index]
            n, e = self.proj.project(item.point.lat, item.point.lon)
            if item.command is NavCommand.TAKEOFF:
                n, e = self.n, self.e
            if self._flying_past is not None:
                dn, de = self._flying_past
                return (self.n + dn, self.e + de, item.point.alt_amsl)
            if (
                self.current < len(self.items)
                and math.hypot(n - self.n, e - self.e) <= item.acceptance_radius_m
                and abs(item.point.alt_amsl - self.alt) < 0.5
            ):
                if self.current in self.fly_past_items:
                    self._flying_past = self._leg_direction(index)
                    return (n, e, item.point.alt_amsl)
                self.current += 1
            return (n, e, item.point.alt_amsl)
        if self.mode is FlightMode.HOLD:
            return self.target
        if self.mode is FlightMode.LAND:
            return (self.n, self.e, self.surface(self.n, self.e) - 1.0)
        if self.mode is FlightMode.RETURN_TO_LAUNCH:
            hn, he = self.proj.project(self.home.lat, self.home.lon)
            if math.hypot(self.n - hn, self.e - he) > 0.3:
                return (hn, he, max(self.alt, self.home.alt_amsl + 15.0))
            return (hn, he, self.home.alt_amsl - 1.0)
        return None

    def _leg_direction(self, index: int) -> tuple[float, float]:
        """Unit (north, east) of the leg that ends at item ``index`` (north if it has none)."""
        n1, e1 = self.proj.project(self.items[index].point.lat, self.items[index].point.lon)
        n0, e0 = (
            self.proj.project(self.items[index - 1].point.lat, self.items[index - 1].point.lon)
            if index > 0
            else (0.0, 0.0)
        )
        h = math.hypot(n1 - n0, e1 - e0)
        return ((n1 - n0) / h, (e1 - e0) / h) if h > 1e-6 else (1.0, 0.0)

    def _move_towards(self, goal: tuple[float, float, float], dt: float) -> None:
        dn, de, dz = goal[0] - self.n, goal[1] - self.e, goal[2] - self.alt
        h = math.hypot(dn, de)
        step_h = min(h, H_SPEED_M_S * dt)
        step_z = max(-V_SPEED_M_S * dt, min(V_SPEED_M_S * dt, dz))
        if h > 1e-9:
            self._move_by(dn / h * step_h, de / h * step_h, step_z, dt)
        else:
            self._move_by(0.0, 0.0, step_z, dt)

    def _move_by(self, dn: float, de: float, dz: float, dt: float) -> None:
        if not self.in_air and dz <= 0:
            self.vel = (0.0, 0.0, 0.0)
            return
        self.n += dn
        self.e += de
        self.alt += dz
        self.vel = (dn / dt, de / dt, -dz / dt) if dt > 0 else (0.0, 0.0, 0.0)

    def _contact(self, now: float, dt: float) -> None:
        surface = self.surface(self.n, self.e)
        if self.alt > surface + 0.2:
            self.in_air = True
            self._landed_at = self._contact_at = None
            return
        if self.alt <= surface:
            self.alt = surface
            self._contact_at = now if self._contact_at is None else self._contact_at
            self.n += self.ground_drift_ne_m_s[0] * dt
            self.e += self.ground_drift_ne_m_s[1] * dt
        on_pad_s = now - self._contact_at if self._contact_at is not None else 0.0
        if self.in_air and self.vel[2] >= 0 and on_pad_s >= self.land_detect_s:
            self.in_air = False
            self._landed_at = now
        if (
            not self.in_air
            and self._landed_at is not None
            and now - self._landed_at >= DISARM_AFTER_S
        ):
            self.armed = False  # PX4's auto-disarm after landing
            self._landed_at = None
