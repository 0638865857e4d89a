"""One simulated PX4 vehicle, whole and stepped in lock-step: ``SimVehicle.step(dt)``.

It composes the physics (``physics.Multicopter``), sensors and estimate
(``sensors``), battery, wind and PX4's flight logic (``autopilot``: commander,
navigator, mission, gripper, parameters). The MAVLink endpoint (``mavlink``)
reads it and feeds it commands; other code may drive it directly::

    vehicle = SimVehicle(world, VehicleSetup(), seed=1)
    vehicle.step(0.02)                       # simulated seconds
    vehicle.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, (1, 0, 0, 0, 0, 0, 0))
    vehicle.truth()                          # true pose, marker, touchdowns (never on MAVLink)

Frames: ``mc.state`` is the truth in the world NED frame; ``estimate`` is what
PX4's EKF reports; ``local_position_m()`` expresses it about the EKF origin
(the boot position, as PX4's LOCAL_POSITION_NED).
"""

from __future__ import annotations

import math
import random
from collections import deque
from dataclasses import dataclass, field

from drone_agent.sim.airframe import AirframeConfig, ControlLimits
from drone_agent.sim.autopilot.commander import Commander
from drone_agent.sim.autopilot.commands import Command, handle_command
from drone_agent.sim.autopilot.context import FlightContext, Home
from drone_agent.sim.autopilot.geofence import Geofence
from drone_agent.sim.autopilot.gripper import Ack, Gripper
from drone_agent.sim.autopilot.mission import MissionStore
from drone_agent.sim.autopilot.navigator import Navigator
from drone_agent.sim.autopilot.params import ParamTable
from drone_agent.sim.battery import Battery, BatteryConfig
from drone_agent.sim.obstacles import ObstacleSensorConfig, scan, solids
from drone_agent.sim.physics import Multicopter
from drone_agent.sim.rotation import Vec3, quat_to_euler
from drone_agent.sim.sensors import (
    Estimate,
    Estimator,
    Gps,
    GpsFix,
    NoiseConfig,
    RangeFinder,
    RangeReading,
)
from drone_agent.sim.wind import WindConfig, WindModel
from drone_agent.sim.world import World
from skydrop_contracts.geo import GeoPoint, LocalProjection

GPS_PERIOD_S = 0.125  # PX4 SIH's GPS: 8 Hz
RANGE_PERIOD_S = 0.05


@dataclass(frozen=True)
class VehicleSetup:
    airframe: AirframeConfig = field(default_factory=AirframeConfig)
    battery: BatteryConfig = field(default_factory=BatteryConfig)
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    wind: WindConfig = field(default_factory=WindConfig)
    start_north_m: float = 0.0  # where it boots, world frame
    start_east_m: float = 0.0
    start_yaw_deg: float = 0.0
    health_checks_s: float = 10.0  # PX4 refuses to arm until its checks pass (EKF converged)
    params: dict[str, float] = field(default_factory=dict)  # PX4 parameter overrides
    obstacle_sensor: ObstacleSensorConfig = field(default_factory=ObstacleSensorConfig)


class SimVehicle:
    def __init__(self, world: World, setup: VehicleSetup, seed: int = 0) -> None:
        self.world = world
        self.setup = setup
        streams = random.Random(seed)
        self.params = ParamTable(setup.params)
        self._limits_version = -1
        self.wind = WindModel(setup.wind, random.Random(streams.getrandbits(32)))
        self.mc = Multicopter(
            setup.airframe,
            ControlLimits.from_params(self.params.as_dict()),
            world,
            wind=self.wind,
            start_north_m=setup.start_north_m,
            start_east_m=setup.start_east_m,
            start_yaw_rad=math.radians(setup.start_yaw_deg),
        )
        self.gps = Gps(setup.noise, world, random.Random(streams.getrandbits(32)))
        self.estimator = Estimator(setup.noise, self.gps, random.Random(streams.getrandbits(32)))
        self.lidar = RangeFinder(setup.noise, world, random.Random(streams.getrandbits(32)))
        self.battery = Battery(setup.battery, setup.airframe)
        self.texts: deque[tuple[int, str]] = deque(maxlen=64)
        self.acks: deque[Ack] = deque(maxlen=64)
        self.store = MissionStore()
        self.gripper = Gripper(self.params, on_release=self._release_parcel)
        self.nav = Navigator(self.store, self.gripper, self.say)
        self.commander = Commander(
            self.params, self.nav, self.store, self.say, setup.health_checks_s
        )
        self.geofence = Geofence(self.params, world.projection, self.say)
        self._solids = solids(world)
        self.home: Home | None = None
        self.origin: LocalProjection | None = None  # the EKF origin
        self._origin_world: Vec3 = (0.0, 0.0, 0.0)
        self.gps_fix: GpsFix = self.gps.read(self.mc.state, 0.0)
        self.estimate: Estimate = self.estimator.update(self.mc.state, 0.0)
        self.range: RangeReading = self.lidar.read(self.mc.state)
        self.touchdowns: list[dict[str, float]] = []
        self.releases: list[dict[str, float]] = []
        self._next_gps_s = 0.0
        self._next_range_s = 0.0
        self._was_landed = True
        self._home_set_at_arming = False

    # ----------------------------------------------------------------- outputs

    @property
    def time_s(self) -> float:
        return self.mc.time_s

    def say(self, severity: int, text: str) -> None:
        self.texts.append((severity, text))

    def context(self) -> FlightContext:
        est = self.estimate
        truth = self.mc.state.position_ned_m
        err = tuple(e - t for e, t in zip(est.position_ned_m, truth, strict=True))
        if self.range.valid:
            height = self.range.distance_m
        elif self.home is not None:
            height = (self.world.ground_alt_amsl - est.position_ned_m[2]) - self.home.alt_amsl
        else:
            height = 0.0
        return FlightContext(
            time_s=self.time_s,
            armed=self.commander.armed,
            landed=self.commander.landed,
            position_m=est.position_ned_m,
            velocity_m_s=est.velocity_ned_m_s,
            yaw_rad=quat_to_euler(est.quaternion)[2],
            estimate_error_m=(err[0], err[1], err[2]),
            height_above_ground_m=height,
            rangefinder_valid=self.range.valid,
            home=self.home,
            params=self.params,
            world=self.world,
        )

    def estimated_geo(self) -> GeoPoint:
        n, e, d = self.estimate.position_ned_m
        lat, lon = self.world.projection.reproject(n, e)
        return GeoPoint(lat=lat, lon=lon, alt_amsl=self.world.ground_alt_amsl - d)

    def local_position_m(self) -> Vec3:
        """The estimate about the EKF origin (LOCAL_POSITION_NED)."""
        if self.origin is None:
            return (0.0, 0.0, 0.0)
        geo = self.estimated_geo()
        n, e = self.origin.project(geo.lat, geo.lon)
        return (n, e, self.origin.ref_alt_amsl_m - geo.alt_amsl)

    def local_to_world_m(self, x: float, y: float, z: float) -> Vec3:
        """A LOCAL_NED point (about the EKF origin) in the estimated world frame."""
        if self.origin is None:
            return (x, y, z)
        lat, lon = self.origin.reproject(x, y)
        n, e = self.world.projection.project(lat, lon)
        return (n, e, self.world.ground_alt_amsl - (self.origin.ref_alt_amsl_m - z))

    def home_geo(self) -> GeoPoint | None:
        if self.home is None:
            return None
        lat, lon = self.world.projection.reproject(self.home.north_m, self.home.east_m)
        return GeoPoint(lat=lat, lon=lon, alt_amsl=self.home.alt_amsl)

    # ----------------------------------------------------------------- stepping

    def command(
        self,
        command: int,
        params: tuple[float, ...],
        source: tuple[int, int] = (255, 190),
        frame: int | None = None,
    ) -> list[Ack]:
        """Execute a MAVLink command as PX4 would; returns the immediate COMMAND_ACKs."""
        padded = tuple(float(v) for v in params) + (0.0,) * (7 - len(params))
        return handle_command(self, Command(command, padded[:7], source, frame))  # type: ignore[arg-type]

    def step(self, dt: float) -> None:
        now = self.time_s
        if now >= self._next_gps_s:
            self.gps_fix = self.gps.read(self.mc.state, GPS_PERIOD_S)
            self._next_gps_s = now + GPS_PERIOD_S
        if now >= self._next_range_s:
            self.range = self.lidar.read(self.mc.state)
            self._next_range_s = now + RANGE_PERIOD_S
        self.estimate = self.estimator.update(self.mc.state, dt)
        self.commander.position_valid = self.estimate.valid
        if self.estimate.valid and self.origin is None:
            geo = self.estimated_geo()
            self.origin = LocalProjection.at(geo)
        if self.estimate.valid:
            self._update_home()
        ctx = self.context()
        self.commander.update(ctx, on_surface=self.mc.state.on_ground)
        self.geofence.update(self.context(), self.commander, self.nav)
        self._record_touchdown()
        if self.params.version != self._limits_version:
            self.mc.limits = ControlLimits.from_params(self.params.as_dict())
            self._limits_version = self.params.version
        self.mc.armed = self.commander.armed
        self.mc.setpoint = self.nav.step(self.context())
        self.mc.step(dt)
        self.battery.step(dt, self.commander.armed, self.mc.thrust_fraction)
        self.commander.battery_remaining = self.battery.remaining
        self.acks.extend(self.gripper.step(self.time_s))
        if not self.commander.armed:
            self._home_set_at_arming = False

    def _update_home(self) -> None:
        """PX4's commander (HomePosition): home where the estimate first becomes valid, again at
        arming, and, disarmed on the ground, wherever the vehicle has moved to (more than
        max(2·eph, 1 m) or max(2·epv, 1.5 m) away); never by itself once set by command."""
        if self.home is None:
            self.set_home_here()
        elif self.commander.armed:
            if not self._home_set_at_arming:
                self._home_set_at_arming = True
                self.set_home_here()
        elif self.commander.landed and self._moved_from_home(self.home):
            self.set_home_here()

    def _moved_from_home(self, home: Home) -> bool:
        n, e, d = self.estimate.position_ned_m
        horizontal = math.hypot(n - home.north_m, e - home.east_m)
        vertical = abs(self.world.ground_alt_amsl - d - home.alt_amsl)
        eph, epv = self.gps_fix.eph_m, self.gps_fix.epv_m
        return horizontal > max(2.0 * eph, 1.0) or vertical > max(2.0 * epv, 1.5)

    def set_home_here(self, force: bool = False) -> None:
        """Home at the estimated position; a home set by command stays unless ``force``
        (MAV_CMD_DO_SET_HOME with "use current")."""
        if self.home is not None and self.home.manual and not force:
            return
        n, e, d = self.estimate.position_ned_m
        yaw = quat_to_euler(self.estimate.quaternion)[2]
        self.home = Home(north_m=n, east_m=e, alt_amsl=self.world.ground_alt_amsl - d, yaw_rad=yaw)

    def _record_touchdown(self) -> None:
        landed = self.commander.landed
        if landed and not self._was_landed:
            n, e, d = self.mc.state.position_ned_m
            self.touchdowns.append({"time_s": self.time_s, "north_m": n, "east_m": e, "down_m": d})
        self._was_landed = landed

    def _release_parcel(self) -> None:
        n, e, d = self.mc.state.position_ned_m
        self.releases.append(
            {
                "time_s": self.time_s,
                "north_m": n,
                "east_m": e,
                "down_m": d,
                "payload_kg": self.mc.payload_kg,
            }
        )
        self.mc.payload_kg = 0.0

    def obstacle_scan_cm(self) -> list[int] | None:
        """The forward distance sensor's 72 sectors now (from the true pose); None: no sensor."""
        cfg = self.setup.obstacle_sensor
        if not cfg.enabled:
            return None
        s = self.mc.state
        n, e, d = s.position_ned_m
        return scan(cfg, self._solids, n, e, self.world.ground_alt_amsl - d, s.euler_rad[2])

    # ----------------------------------------------------------------- truth

    def truth(self) -> dict[str, object]:
        """Ground truth for evaluation (debug endpoint / log only, never MAVLink)."""
        s = self.mc.state
        lat, lon = self.world.projection.reproject(s.position_ned_m[0], s.position_ned_m[1])
        markers = [
            {
                "name": m.name,
                "north_m": m.north_m,
                "east_m": m.east_m,
                "alt_amsl": m.alt_amsl,
                "heading_deg": math.degrees(m.heading_rad),
                "size_m": m.size_m,
            }
            for m in self.world.markers
        ]
        roll, pitch, yaw = s.euler_rad
        return {
            "time_s": s.time_s,
            "position_ned_m": list(s.position_ned_m),
            "lat": lat,
            "lon": lon,
            "alt_amsl": self.world.ground_alt_amsl - s.position_ned_m[2],
            "velocity_ned_m_s": list(s.velocity_ned_m_s),
            "quaternion": list(s.quaternion),
            "euler_deg": [math.degrees(roll), math.degrees(pitch), math.degrees(yaw)],
            "on_ground": s.on_ground,
            "wind_ned_m_s": list(s.wind_ned_m_s),
            "gps_error_ned_m": list(self.gps_fix.error_ned_m),
            "payload_kg": self.mc.payload_kg,
            "battery_remaining": self.battery.remaining,
            "armed": self.commander.armed,
            "nav_state": self.commander.nav_state.name,
            "markers": markers,
            "touchdowns": list(self.touchdowns),
            "releases": list(self.releases),
            "obstacles": [
                {
                    "name": o.name,
                    "shape": o.shape,
                    "north_m": o.north_m,
                    "east_m": o.east_m,
                    "top_alt_amsl": o.top_alt_amsl,
                    "distance_m": o.horizontal_distance_m(*s.position_ned_m[:2]),
                }
                for o in self.world.obstacles
            ],
            "geofence": {
                "areas": len(self.geofence.areas),
                "breached": self.geofence.breached,
                "breaches": list(self.geofence.breaches),
            },
        }
