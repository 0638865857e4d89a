"""Sensors and the state estimate, each seeded, each reading a ``VehicleState`` (the truth).

Use with the lock-step physics (``physics.py``)::

    rng = random.Random(seed)
    noise = NoiseConfig()                      # the [noise] section of a world file
    gps = Gps(noise, world, rng)
    lidar = RangeFinder(noise, world, rng)
    estimator = Estimator(noise, gps, rng)
    ...
    state = mc.step(dt)
    fix = gps.read(state, dt)                  # GpsFix: lat/lon/alt AMSL, velocity, fix type
    est = estimator.update(state, dt)          # Estimate: what PX4's EKF would report
    h = lidar.read(state)                      # RangeReading: distance along the beam, valid flag

* ``Gps``: position = truth + a slow drift (first-order Gauss-Markov, correlation
  time ``gps_drift_time_constant_s``) + white noise; 3-D fix after
  ``gps_fix_delay_s`` unless ``gps_fix`` is false (then no fix, as a vehicle
  indoors or with a broken receiver).
* ``Estimator``: the EKF's output. It follows the GPS drift (an EKF cannot see
  a slowly wandering GPS error), smooths the receiver's white noise into a small
  error that wanders over about a second (an EKF propagating an IMU cannot jump
  between steps), and adds small attitude noise. Its velocity error is not white: PX4's EKF
  corrects its velocity with its position innovations, so the error wanders for seconds
  (PX4 SIH: 0.02 m/s per axis, 1/e in 2.5 s), and integrated over a 20 s descent it parts
  from the truth by decimetres. ``Estimate.position_ned_m`` is in the *world* frame; the
  MAVLink layer re-expresses it about the EKF origin.
* ``RangeFinder``: a 1-D LiDAR on the body z axis (pointing down), mounted
  ``rangefinder_offset_down_m`` below the centre of mass. It measures along the
  tilted beam to the roof or ground it hits (``World.surface_alt_amsl``), with
  white noise and the sensor's range limits: outside them the reading is
  clamped and flagged invalid (``signal_quality`` 0), as PX4's drivers do.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass
from typing import TYPE_CHECKING

from pydantic import BaseModel, ConfigDict, Field

from drone_agent.sim.rotation import Quat, Vec3, quat_from_euler, quat_mul, quat_to_mat

if TYPE_CHECKING:
    from drone_agent.sim.physics import VehicleState
    from drone_agent.sim.world import World


EKF_ERROR_TIME_CONSTANT_S = 1.0  # how long the fused position error takes to change


class NoiseConfig(BaseModel):
    """The ``[noise]`` section of a world file: sensor errors and limits."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    gps_fix: bool = True
    gps_fix_delay_s: float = Field(default=2.0, ge=0.0, description="time from boot to a 3-D fix")
    gps_satellites: int = Field(default=16, ge=0, le=40)
    gps_horizontal_std_m: float = Field(default=0.3, ge=0.0, description="white noise per axis")
    gps_vertical_std_m: float = Field(default=0.5, ge=0.0)
    gps_drift_std_m: float = Field(
        default=0.8, ge=0.0, description="slow wander per horizontal axis"
    )
    gps_drift_time_constant_s: float = Field(default=120.0, gt=0.0)
    gps_velocity_std_m_s: float = Field(default=0.05, ge=0.0)
    ekf_velocity_std_m_s: float = Field(
        default=0.02, ge=0.0, description="EKF velocity error per horizontal axis (Gauss-Markov)"
    )
    ekf_velocity_time_constant_s: float = Field(default=2.5, gt=0.0)
    attitude_std_deg: float = Field(default=0.15, ge=0.0, description="roll/pitch estimate noise")
    heading_std_deg: float = Field(default=0.5, ge=0.0)
    rangefinder_std_m: float = Field(default=0.02, ge=0.0)
    rangefinder_min_m: float = Field(default=0.05, ge=0.0)
    rangefinder_max_m: float = Field(default=50.0, gt=0.0)
    rangefinder_offset_down_m: float = Field(
        default=0.22, description="beam origin below the centre of mass"
    )

    @classmethod
    def noiseless(cls) -> NoiseConfig:
        return cls(
            gps_horizontal_std_m=0.0,
            gps_vertical_std_m=0.0,
            gps_drift_std_m=0.0,
            gps_velocity_std_m_s=0.0,
            ekf_velocity_std_m_s=0.0,
            attitude_std_deg=0.0,
            heading_std_deg=0.0,
            rangefinder_std_m=0.0,
        )


# Receivers to simulate, by kind: the defaults are a standalone (single-band, SBAS) GNSS
# receiver; an RTK-fixed one holds 1-2 cm and barely wanders.
GNSS_RECEIVERS: dict[str, NoiseConfig] = {
    "standalone": NoiseConfig(),
    "rtk": NoiseConfig(gps_horizontal_std_m=0.02, gps_vertical_std_m=0.03, gps_drift_std_m=0.02),
}


@dataclass(frozen=True)
class GpsFix:
    time_s: float
    fix_type: int  # MAVLink GPS_FIX_TYPE: 0/1 none, 3 = 3-D
    satellites: int
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    velocity_ned_m_s: Vec3
    eph_m: float
    epv_m: float
    error_ned_m: Vec3  # the error this fix carries (truth side only; never sent)

    @property
    def has_fix(self) -> bool:
        return self.fix_type >= 3


@dataclass(frozen=True)
class Estimate:
    position_ned_m: Vec3  # world frame, like VehicleState
    velocity_ned_m_s: Vec3
    quaternion: Quat
    angular_velocity_body_rad_s: Vec3
    valid: bool  # False until the GPS fix arrives (PX4: no global position yet)


@dataclass(frozen=True)
class RangeReading:
    distance_m: float
    valid: bool

    @property
    def signal_quality(self) -> int:
        return 100 if self.valid else 0


class Gps:
    def __init__(self, noise: NoiseConfig, world: World, rng: random.Random) -> None:
        self.noise = noise
        self.world = world
        self.rng = rng
        self._drift = [0.0, 0.0, 0.0]
        self.last: GpsFix | None = None

    def read(self, state: VehicleState, dt: float) -> GpsFix:
        n = self.noise
        g = self.rng.gauss
        if n.gps_drift_std_m > 0.0 and dt > 0.0:
            a = math.exp(-dt / n.gps_drift_time_constant_s)
            b = math.sqrt(1.0 - a * a) * n.gps_drift_std_m
            for i in range(2):
                self._drift[i] = a * self._drift[i] + b * g(0.0, 1.0)
            self._drift[2] = a * self._drift[2] + 1.5 * b * g(0.0, 1.0)
        has_fix = n.gps_fix and state.time_s >= n.gps_fix_delay_s
        err = (
            self._drift[0] + n.gps_horizontal_std_m * g(0.0, 1.0),
            self._drift[1] + n.gps_horizontal_std_m * g(0.0, 1.0),
            self._drift[2] + n.gps_vertical_std_m * g(0.0, 1.0),
        )
        p = state.position_ned_m
        lat, lon = self.world.projection.reproject(p[0] + err[0], p[1] + err[1])
        v = state.velocity_ned_m_s
        sv = n.gps_velocity_std_m_s
        fix = GpsFix(
            time_s=state.time_s,
            fix_type=3 if has_fix else 1,
            satellites=n.gps_satellites if has_fix else min(n.gps_satellites, 3),
            lat_deg=lat if has_fix else 0.0,
            lon_deg=lon if has_fix else 0.0,
            alt_amsl_m=self.world.ground_alt_amsl - p[2] - err[2] if has_fix else 0.0,
            velocity_ned_m_s=(
                v[0] + sv * g(0.0, 1.0),
                v[1] + sv * g(0.0, 1.0),
                v[2] + sv * g(0.0, 1.0),
            ),
            eph_m=max(0.5, 1.5 * n.gps_horizontal_std_m + 0.3) if has_fix else 99.99,
            epv_m=max(0.8, 1.5 * n.gps_vertical_std_m + 0.5) if has_fix else 99.99,
            error_ned_m=err,
        )
        self.last = fix
        return fix

    @property
    def drift_ned_m(self) -> Vec3:
        return (self._drift[0], self._drift[1], self._drift[2])


class Estimator:
    """What PX4's EKF reports: truth plus the GPS drift it cannot observe, and a little noise."""

    def __init__(self, noise: NoiseConfig, gps: Gps, rng: random.Random) -> None:
        self.noise = noise
        self.gps = gps
        self.rng = rng
        # What is left of the GPS's white noise after fusion: 0.2 of it, correlated over
        # EKF_ERROR_TIME_CONSTANT_S (a first-order Gauss-Markov), drawn stationary.
        self._small_std = 0.2 * noise.gps_horizontal_std_m
        self._small = [self._small_std * rng.gauss(0.0, 1.0) for _ in range(3)]
        self._velocity_error = [noise.ekf_velocity_std_m_s * rng.gauss(0.0, 1.0) for _ in range(3)]

    def update(self, state: VehicleState, dt: float) -> Estimate:
        n = self.noise
        g = self.rng.gauss
        if dt > 0.0:
            a = math.exp(-dt / EKF_ERROR_TIME_CONSTANT_S)
            b = math.sqrt(1.0 - a * a) * self._small_std
            self._small = [a * e + b * g(0.0, 1.0) for e in self._small]
            a = math.exp(-dt / n.ekf_velocity_time_constant_s)
            b = math.sqrt(1.0 - a * a) * n.ekf_velocity_std_m_s
            self._velocity_error = [a * e + b * g(0.0, 1.0) for e in self._velocity_error]
        d = self.gps.drift_ned_m
        p = state.position_ned_m
        pos = (
            p[0] + d[0] + self._small[0],
            p[1] + d[1] + self._small[1],
            p[2] + d[2] + self._small[2],
        )
        v, ev = state.velocity_ned_m_s, self._velocity_error
        vel = (v[0] + ev[0], v[1] + ev[1], v[2] + ev[2])
        tilt = math.radians(n.attitude_std_deg)
        dq = quat_from_euler(
            tilt * g(0.0, 1.0), tilt * g(0.0, 1.0), math.radians(n.heading_std_deg) * g(0.0, 1.0)
        )
        last = self.gps.last
        return Estimate(
            position_ned_m=pos,
            velocity_ned_m_s=vel,
            quaternion=quat_mul(state.quaternion, dq),
            angular_velocity_body_rad_s=state.angular_velocity_body_rad_s,
            valid=last is not None and last.has_fix,
        )


class RangeFinder:
    def __init__(self, noise: NoiseConfig, world: World, rng: random.Random) -> None:
        self.noise = noise
        self.world = world
        self.rng = rng

    def true_distance_m(self, state: VehicleState) -> float:
        """Distance along the beam (body +z) from the sensor to the surface it hits; inf if none."""
        r = quat_to_mat(state.quaternion)
        beam = (r[0][2], r[1][2], r[2][2])  # body z in NED
        if beam[2] <= 1e-3:
            return math.inf
        off = self.noise.rangefinder_offset_down_m
        p = state.position_ned_m
        origin = (p[0] + beam[0] * off, p[1] + beam[1] * off, p[2] + beam[2] * off)
        alt = self.world.ground_alt_amsl - origin[2]
        # Flat surfaces: find the hit by refining where the beam meets the surface under it.
        n_hit, e_hit = origin[0], origin[1]
        dist = math.inf
        for _ in range(3):
            height = alt - self.world.surface_alt_amsl(n_hit, e_hit)
            if height <= 0.0:
                return 0.0
            dist = height / beam[2]
            n_hit, e_hit = origin[0] + beam[0] * dist, origin[1] + beam[1] * dist
        return dist

    def read(self, state: VehicleState) -> RangeReading:
        n = self.noise
        d = self.true_distance_m(state) + n.rangefinder_std_m * self.rng.gauss(0.0, 1.0)
        if not math.isfinite(d) or d > n.rangefinder_max_m:
            return RangeReading(n.rangefinder_max_m, False)
        if d < n.rangefinder_min_m:
            return RangeReading(n.rangefinder_min_m, False)
        return RangeReading(d, True)
