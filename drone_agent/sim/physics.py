"""Multicopter model with PX4's position/velocity controller, stepped in lock-step.

This is the simulator's flight core and the part other code drives directly,
without MAVLink (the vision landing bench, benchmarks)::

    import random
    from drone_agent.sim.airframe import AirframeConfig, ControlLimits
    from drone_agent.sim.physics import Multicopter, Setpoint
    from drone_agent.sim.wind import WindConfig, WindModel
    from drone_agent.sim.world import World

    world = World.load()
    wind = WindModel(WindConfig(speed_m_s=5.0, gust_std_m_s=1.0), random.Random(1))
    mc = Multicopter(AirframeConfig(), ControlLimits(), world, wind=wind)
    mc.armed = True
    mc.setpoint = Setpoint.velocity(0.0, 0.0, -1.0)   # climb at 1 m/s (NED: down is +)
    for _ in range(500):
        state = mc.step(0.01)                          # seconds of simulated time
    state.position_ned_m, state.velocity_ned_m_s, state.quaternion, state.yaw_rad
    state.rotation_ned_body()                          # numpy 3x3, body FRD -> NED

Frames and units: positions are metres in the world's NED frame about the world
origin (the home pad, on the ground; ``World.projection``); the position is the
centre of mass, ``AirframeConfig.gear_height_m`` above the surface when landed.
Velocities m/s NED, attitude body FRD -> NED (``rotation.py``), time seconds.

Setpoints mirror PX4's ``trajectory_setpoint``: per axis, a finite position is
tracked by the position P loop (plus the velocity as feed-forward), else a
finite velocity is tracked directly, else the axis holds still. Offboard
setpoints go straight to the controller (``smooth=False``, as PX4's offboard);
auto modes (``smooth=True``) ramp the velocity setpoint within the acceleration
limits as PX4's auto trajectories do.

The controller is PX4's ``PositionControl``: position P (MPC_XY_P, MPC_Z_P),
velocity PID with integrator (MPC_*_VEL_*_ACC), speed limits (MPC_XY_VEL_MAX,
MPC_Z_VEL_MAX_UP/DN), tilt limit (MPC_TILTMAX_AIR) with vertical thrust
priority, and the thrust direction turned into an attitude with
``bodyzToAttitude``. The airframe tilts toward the commanded thrust with a
first-order lag; thrust, quadratic drag on the air-relative velocity (so wind
pushes the vehicle and the velocity integrator takes seconds to reject it) and
gravity move it. The surface under the vehicle (``World.surface_alt_amsl``:
ground or roof) stops it.

"The paper" is the reference paper cited in docs/architecture.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from drone_agent.sim.airframe import GRAVITY_M_S2, AirframeConfig, ControlLimits
from drone_agent.sim.rotation import (
    Mat3,
    Quat,
    Vec3,
    body_rates_between,
    body_z_to_attitude,
    mat_to_quat,
    quat_to_euler,
    quat_to_mat,
    wrap_pi,
)
from drone_agent.sim.wind import WindModel

if TYPE_CHECKING:
    from drone_agent.sim.world import World

NAN = float("nan")


@dataclass(frozen=True)
class Setpoint:
    """What the controller tracks (PX4 ``trajectory_setpoint``); NaN leaves an axis free."""

    position_ned_m: Vec3 = (NAN, NAN, NAN)
    velocity_ned_m_s: Vec3 = (NAN, NAN, NAN)
    yaw_rad: float = NAN  # NaN keeps the heading (unless yaw_rate_rad_s is given)
    yaw_rate_rad_s: float = NAN
    smooth: bool = False  # True in auto modes: ramp within MPC_ACC_* limits
    max_speed_xy_m_s: float = NAN  # e.g. MPC_XY_CRUISE or DO_CHANGE_SPEED; NaN: MPC_XY_VEL_MAX
    max_speed_up_m_s: float = NAN
    max_speed_down_m_s: float = NAN

    @classmethod
    def velocity(cls, vn: float, ve: float, vd: float, yaw_rad: float = NAN) -> Setpoint:
        return cls(velocity_ned_m_s=(vn, ve, vd), yaw_rad=yaw_rad)

    @classmethod
    def position(
        cls, n: float, e: float, d: float, yaw_rad: float = NAN, smooth: bool = True
    ) -> Setpoint:
        return cls(position_ned_m=(n, e, d), yaw_rad=yaw_rad, smooth=smooth)

    def with_limits(self, xy: float = NAN, up: float = NAN, down: float = NAN) -> Setpoint:
        return replace(self, max_speed_xy_m_s=xy, max_speed_up_m_s=up, max_speed_down_m_s=down)


@dataclass(frozen=True)
class VehicleState:
    """True state after a step (truth; sensors add their errors on top)."""

    time_s: float
    position_ned_m: Vec3
    velocity_ned_m_s: Vec3
    acceleration_ned_m_s2: Vec3
    quaternion: Quat  # (w, x, y, z), body FRD -> NED
    angular_velocity_body_rad_s: Vec3
    on_ground: bool
    thrust_n: float
    mass_kg: float
    wind_ned_m_s: Vec3

    @property
    def euler_rad(self) -> Vec3:
        """(roll, pitch, yaw), ZYX."""
        return quat_to_euler(self.quaternion)

    @property
    def yaw_rad(self) -> float:
        return self.euler_rad[2]

    def rotation_ned_body(self) -> np.ndarray:
        """R_ned_body as a numpy 3x3 (columns: body x, y, z axes in NED)."""
        return np.array(quat_to_mat(self.quaternion))


@dataclass
class Multicopter:
    airframe: AirframeConfig
    limits: ControlLimits
    world: World
    wind: WindModel = field(default_factory=WindModel.calm)
    start_north_m: float = 0.0
    start_east_m: float = 0.0
    start_yaw_rad: float = 0.0
    max_substep_s: float = 0.01

    armed: bool = field(default=False, init=False)
    setpoint: Setpoint = field(default_factory=Setpoint, init=False)

    def __post_init__(self) -> None:
        self.payload_kg = self.airframe.payload_kg
        n, e = self.start_north_m, self.start_east_m
        self._t = 0.0
        self._pos = [n, e, self.ground_down_m(n, e)]
        self._vel = [0.0, 0.0, 0.0]
        self._acc: Vec3 = (0.0, 0.0, 0.0)
        self._body_z: Vec3 = (0.0, 0.0, 1.0)
        self._yaw = self.start_yaw_rad
        self._R: Mat3 = body_z_to_attitude(self._body_z, self._yaw)
        self._q: Quat = mat_to_quat(self._R)
        self._rates: Vec3 = (0.0, 0.0, 0.0)
        self._thrust = 0.0
        self._on_ground = True
        self._vel_int = [0.0, 0.0, 0.0]
        self._vel_sp_smooth: list[float] = [0.0, 0.0, 0.0]

    # ----------------------------------------------------------------- queries

    @property
    def mass_kg(self) -> float:
        return self.airframe.mass_empty_kg + self.payload_kg

    @property
    def time_s(self) -> float:
        return self._t

    @property
    def thrust_fraction(self) -> float:
        """Collective thrust as a fraction of the maximum (drives the battery draw)."""
        return self._thrust / self.airframe.max_thrust_n

    def ground_down_m(self, north_m: float, east_m: float) -> float:
        """NED down coordinate of the centre of mass when resting on the surface there."""
        surface = self.world.surface_alt_amsl(north_m, east_m)
        return self.world.ground_alt_amsl - surface - self.airframe.gear_height_m

    @property
    def state(self) -> VehicleState:
        return VehicleState(
            time_s=self._t,
            position_ned_m=(self._pos[0], self._pos[1], self._pos[2]),
            velocity_ned_m_s=(self._vel[0], self._vel[1], self._vel[2]),
            acceleration_ned_m_s2=self._acc,
            quaternion=self._q,
            angular_velocity_body_rad_s=self._rates,
            on_ground=self._on_ground,
            thrust_n=self._thrust,
            mass_kg=self.mass_kg,
            wind_ned_m_s=self.wind.velocity_ned_m_s,
        )

    # ----------------------------------------------------------------- stepping

    def step(self, dt: float) -> VehicleState:
        """Advance ``dt`` seconds (split into substeps of at most ``max_substep_s``)."""
        if dt <= 0.0:
            return self.state
        n = max(1, math.ceil(dt / self.max_substep_s - 1e-9))
        h = dt / n
        for _ in range(n):
            self._substep(h)
        return self.state

    def _substep(self, h: float) -> None:
        wind = self.wind.step(h)
        m = self.mass_kg
        if self.armed:
            acc_sp, yaw_sp = self._control(h)
            self._attitude_and_thrust(acc_sp, yaw_sp, h, m)
        else:
            self._thrust = 0.0
            self._vel_int = [0.0, 0.0, 0.0]
            self._level(h)
        q_prev = self._q
        self._R = body_z_to_attitude(self._body_z, self._yaw)
        self._q = mat_to_quat(self._R)
        self._rates = body_rates_between(q_prev, self._q, h)

        vx, vy, vz = self._vel
        ax_, ay_, az_ = vx - wind[0], vy - wind[1], vz - wind[2]
        speed_air = math.sqrt(ax_ * ax_ + ay_ * ay_ + az_ * az_)
        c = self.airframe.drag_coefficient_kg_m * speed_air
        bz = self._body_z
        t = self._thrust
        acc = (
            (-t * bz[0] - c * ax_) / m,
            (-t * bz[1] - c * ay_) / m,
            (-t * bz[2] - c * az_) / m + GRAVITY_M_S2,
        )
        for i in range(3):
            self._vel[i] += acc[i] * h
            self._pos[i] += self._vel[i] * h
        ground_d = self.ground_down_m(self._pos[0], self._pos[1])
        if self._pos[2] >= ground_d and (acc[2] >= 0.0 or self._vel[2] >= 0.0):
            # Resting on the surface: the legs take whatever the thrust does not.
            self._pos[2] = ground_d
            self._vel = [0.0, 0.0, 0.0]
            acc = (0.0, 0.0, 0.0)
            self._on_ground = True
        else:
            self._on_ground = False
        self._acc = acc
        self._t += h

    def _level(self, h: float) -> None:
        if self._on_ground:
            a = 1.0 - math.exp(-h / self.airframe.attitude_time_constant_s)
            z = self._body_z
            self._body_z = _unit((z[0] * (1 - a), z[1] * (1 - a), z[2] + (1.0 - z[2]) * a))

    def _control(self, h: float) -> tuple[Vec3, float]:
        sp = self.setpoint
        lim = self.limits
        vel_target = [0.0, 0.0, 0.0]
        gains = (lim.xy_p, lim.xy_p, lim.z_p)
        for i in range(3):
            p, v = sp.position_ned_m[i], sp.velocity_ned_m_s[i]
            ff = v if math.isfinite(v) else 0.0
            if math.isfinite(p):
                vel_target[i] = gains[i] * (p - self._pos[i]) + ff
            else:
                vel_target[i] = ff
        xy_max = lim.xy_vel_max_m_s
        if math.isfinite(sp.max_speed_xy_m_s):
            xy_max = min(xy_max, sp.max_speed_xy_m_s)
        up = lim.z_vel_max_up_m_s if not math.isfinite(sp.max_speed_up_m_s) else sp.max_speed_up_m_s
        down = (
            lim.z_vel_max_dn_m_s
            if not math.isfinite(sp.max_speed_down_m_s)
            else sp.max_speed_down_m_s
        )
        _limit_xy(vel_target, xy_max)
        vel_target[2] = min(max(vel_target[2], -up), down)

        acc_ff = [0.0, 0.0, 0.0]
        if sp.smooth:
            vs = self._vel_sp_smooth
            want = [(vel_target[i] - vs[i]) * 2.0 for i in range(3)]
            _limit_xy(want, lim.acc_hor_m_s2)
            want[2] = min(max(want[2], -lim.acc_up_m_s2), lim.acc_down_m_s2)
            for i in range(3):
                vs[i] += want[i] * h
            acc_ff = want
            vel_sp = list(vs)
        else:
            vel_sp = vel_target
            self._vel_sp_smooth = list(self._vel)

        if self._on_ground and vel_sp[2] >= -0.05:
            # PX4 keeps the integrators reset until the vehicle is asked to leave the ground.
            self._vel_int = [0.0, 0.0, 0.0]
            self._vel_sp_smooth = [0.0, 0.0, 0.0]
        pg = (lim.xy_vel_p, lim.xy_vel_p, lim.z_vel_p)
        ig = (lim.xy_vel_i, lim.xy_vel_i, lim.z_vel_i)
        dg = (lim.xy_vel_d, lim.xy_vel_d, 0.0)
        acc_sp = [0.0, 0.0, 0.0]
        for i in range(3):
            err = vel_sp[i] - self._vel[i]
            acc_sp[i] = pg[i] * err + self._vel_int[i] - dg[i] * self._acc[i] + acc_ff[i]
            self._vel_int[i] = max(
                -GRAVITY_M_S2, min(GRAVITY_M_S2, self._vel_int[i] + ig[i] * err * h)
            )

        yaw_sp = sp.yaw_rad
        if not math.isfinite(yaw_sp):
            rate = sp.yaw_rate_rad_s if math.isfinite(sp.yaw_rate_rad_s) else 0.0
            yaw_sp = self._yaw + rate * 0.1
        return (acc_sp[0], acc_sp[1], acc_sp[2]), yaw_sp

    def _attitude_and_thrust(self, acc_sp: Vec3, yaw_sp: float, h: float, m: float) -> None:
        lim = self.limits
        # Specific force wanted (NED): acceleration minus gravity, as PX4's _accelerationControl.
        fx, fy = acc_sp[0], acc_sp[1]
        fz = min(acc_sp[2] - GRAVITY_M_S2, -0.1 * GRAVITY_M_S2)
        horiz = math.hypot(fx, fy)
        max_h = -fz * math.tan(lim.tilt_max_rad)
        if horiz > max_h:
            fx, fy = fx * max_h / horiz, fy * max_h / horiz
        f_norm = math.sqrt(fx * fx + fy * fy + fz * fz)
        z_des = (fx / f_norm, fy / f_norm, fz / f_norm)
        z_des = (-z_des[0], -z_des[1], -z_des[2])  # body z points down, against the thrust
        self._thrust = min(m * f_norm, self.airframe.max_thrust_n)

        # Tilt toward the wanted thrust direction with a first-order lag and a rate limit.
        z = self._body_z
        a = 1.0 - math.exp(-h / self.airframe.attitude_time_constant_s)
        target = _unit(
            (
                z[0] + (z_des[0] - z[0]) * a,
                z[1] + (z_des[1] - z[1]) * a,
                z[2] + (z_des[2] - z[2]) * a,
            )
        )
        cos_step = max(-1.0, min(1.0, target[0] * z[0] + target[1] * z[1] + target[2] * z[2]))
        max_step = math.radians(self.airframe.max_tilt_rate_deg_s) * h
        step = math.acos(cos_step)
        if step > max_step:
            k = max_step / step
            target = _unit(
                (
                    z[0] + (target[0] - z[0]) * k,
                    z[1] + (target[1] - z[1]) * k,
                    z[2] + (target[2] - z[2]) * k,
                )
            )
        self._body_z = target

        err = wrap_pi(yaw_sp - self._yaw)
        rate = max(-lim.yaw_rate_max_rad_s, min(lim.yaw_rate_max_rad_s, self.airframe.yaw_p * err))
        self._yaw = wrap_pi(self._yaw + rate * h)


def _unit(v: Vec3) -> Vec3:
    n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    return (v[0] / n, v[1] / n, v[2] / n)


def _limit_xy(v: list[float], limit: float) -> None:
    s = math.hypot(v[0], v[1])
    if s > limit > 0.0:
        v[0] *= limit / s
        v[1] *= limit / s
    elif limit <= 0.0:
        v[0] = v[1] = 0.0
