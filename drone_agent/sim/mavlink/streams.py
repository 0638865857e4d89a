"""PX4's telemetry streams: what each message carries and how often it goes out.

Default rates are PX4 1.15's (``Mavlink::configure_streams_to_default``) for the
link's mode, with PX4 SITL's ``px4-rc.mavlink`` overrides on the GCS link
(50 Hz attitude and positions). Rates are in simulated time, as PX4 SITL in
lock-step: at a speed factor of 3 the wall-clock rates triple. GPS_RAW_INT
follows the receiver (8 Hz), HEARTBEAT is 1 Hz on every link and cannot be
changed. SET_MESSAGE_INTERVAL changes a rate per link (``Schedule``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import common as mav

from drone_agent.sim.autopilot.context import SetpointKind
from drone_agent.sim.mavlink import status_streams
from drone_agent.sim.obstacles import obstacle_distance
from drone_agent.sim.rotation import quat_to_euler

if TYPE_CHECKING:
    from drone_agent.sim.vehicle import SimVehicle

Builder = Callable[["SimVehicle"], mav.MAVLink_message | None]
GPS_RATE_HZ = 8.0

ONBOARD_RATES_HZ = {
    "LOCAL_POSITION_NED": 30.0,
    "ATTITUDE": 100.0,
    "ALTITUDE": 10.0,
    "DISTANCE_SENSOR": 10.0,
    "ATTITUDE_QUATERNION": 50.0,
    "BATTERY_STATUS": 0.5,
    "EXTENDED_SYS_STATE": 5.0,
    "GLOBAL_POSITION_INT": 50.0,
    "GPS_RAW_INT": GPS_RATE_HZ,
    "HOME_POSITION": 0.5,
    "OBSTACLE_DISTANCE": 10.0,
    "SYS_STATUS": 5.0,
    "SYSTEM_TIME": 1.0,
    "VFR_HUD": 10.0,
    **status_streams.RATES_HZ,
}
NORMAL_RATES_HZ = {
    "ALTITUDE": 1.0,
    "ATTITUDE": 50.0,
    "ATTITUDE_QUATERNION": 50.0,
    "BATTERY_STATUS": 0.5,
    "DISTANCE_SENSOR": 0.5,
    "EXTENDED_SYS_STATE": 1.0,
    "GLOBAL_POSITION_INT": 50.0,
    "GPS_RAW_INT": 5.0,
    "HOME_POSITION": 0.5,
    "LOCAL_POSITION_NED": 50.0,
    "OBSTACLE_DISTANCE": 1.0,
    "SYS_STATUS": 1.0,
    "VFR_HUD": 4.0,
}

# SYS_STATUS sensor bits PX4 SITL reports present (gyro, accel, mag, baro, GPS, AHRS,
# motors, battery, prearm; RC absent as SITL without a joystick).
_SENSORS = (
    mav.MAV_SYS_STATUS_SENSOR_3D_GYRO
    | mav.MAV_SYS_STATUS_SENSOR_3D_ACCEL
    | mav.MAV_SYS_STATUS_SENSOR_3D_MAG
    | mav.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
    | mav.MAV_SYS_STATUS_SENSOR_GPS
    | mav.MAV_SYS_STATUS_AHRS
    | mav.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    | mav.MAV_SYS_STATUS_SENSOR_BATTERY
    | mav.MAV_SYS_STATUS_PREARM_CHECK
)


def _ms(v: SimVehicle) -> int:
    return int(v.time_s * 1000.0) & 0xFFFFFFFF


def _us(v: SimVehicle) -> int:
    return int(v.time_s * 1e6)


def heartbeat(v: SimVehicle) -> mav.MAVLink_message:
    c = v.commander
    if v.time_s < 1.0:
        status = mav.MAV_STATE_UNINIT
    elif c.armed:
        status = mav.MAV_STATE_ACTIVE
    else:
        status = mav.MAV_STATE_STANDBY
    return mav.MAVLink_heartbeat_message(
        mav.MAV_TYPE_HEXAROTOR,
        mav.MAV_AUTOPILOT_PX4,
        c.nav_state.base_mode(c.armed),
        c.nav_state.custom_mode,
        status,
        3,
    )


def sys_status(v: SimVehicle) -> mav.MAVLink_message:
    health = _SENSORS & ~mav.MAV_SYS_STATUS_PREARM_CHECK
    if not v.gps_fix.has_fix:
        health &= ~mav.MAV_SYS_STATUS_SENSOR_GPS
    if not v.estimate.valid:
        health &= ~mav.MAV_SYS_STATUS_AHRS
    if v.commander.can_arm(v.context()):
        health |= mav.MAV_SYS_STATUS_PREARM_CHECK
    b = v.battery
    return mav.MAVLink_sys_status_message(
        _SENSORS,
        _SENSORS,
        health,
        250,
        int(b.voltage_v * 1000.0),
        int(b.current_a * 100.0),
        math.ceil(b.remaining * 100.0),
        0,
        0,
        0,
        0,
        0,
        0,
    )


def battery_status(v: SimVehicle) -> mav.MAVLink_message:
    b = v.battery
    # PX4 without per-cell monitoring: the pack voltage in voltages[0], the rest unused.
    cells = [min(int(b.voltage_v * 1000.0), 65534)] + [65535] * 9
    remaining_pct = math.ceil(b.remaining * 100.0)
    p = v.params
    state = mav.MAV_BATTERY_CHARGE_STATE_OK
    if b.remaining < p["BAT_EMERGEN_THR"]:
        state = mav.MAV_BATTERY_CHARGE_STATE_EMERGENCY
    elif b.remaining < p["BAT_CRIT_THR"]:
        state = mav.MAV_BATTERY_CHARGE_STATE_CRITICAL
    elif b.remaining < p["BAT_LOW_THR"]:
        state = mav.MAV_BATTERY_CHARGE_STATE_LOW
    return mav.MAVLink_battery_status_message(
        0,
        mav.MAV_BATTERY_FUNCTION_ALL,
        mav.MAV_BATTERY_TYPE_LIPO,
        32767,
        cells,
        int(b.current_a * 100.0),
        int(b.consumed_mah),
        -1,
        remaining_pct,
        int(b.time_remaining_s()),
        state,
        [0, 0, 0, 0],
        0,
        0,
    )


def gps_raw_int(v: SimVehicle) -> mav.MAVLink_message:
    f = v.gps_fix
    vn, ve, vd = f.velocity_ned_m_s
    speed = math.hypot(vn, ve)
    cog = int((math.degrees(math.atan2(ve, vn)) % 360.0) * 100.0) if speed > 0.1 else 65535
    return mav.MAVLink_gps_raw_int_message(
        int(f.time_s * 1e6),
        f.fix_type,
        int(f.lat_deg * 1e7),
        int(f.lon_deg * 1e7),
        int(f.alt_amsl_m * 1000.0),
        int(f.eph_m * 100.0),
        int(f.epv_m * 100.0),
        int(speed * 100.0),
        cog,
        f.satellites,
        int(f.alt_amsl_m * 1000.0),
        int(f.eph_m * 1000.0),
        int(f.epv_m * 1000.0),
        400,
        0,
        0,
    )


def global_position_int(v: SimVehicle) -> mav.MAVLink_message | None:
    if not v.estimate.valid:
        return None  # PX4 sends it only with a valid global position
    geo = v.estimated_geo()
    home_alt = v.home.alt_amsl if v.home else geo.alt_amsl
    vn, ve, vd = v.estimate.velocity_ned_m_s
    yaw = quat_to_euler(v.estimate.quaternion)[2]
    return mav.MAVLink_global_position_int_message(
        _ms(v),
        int(geo.lat * 1e7),
        int(geo.lon * 1e7),
        int(geo.alt_amsl * 1000.0),
        int((geo.alt_amsl - home_alt) * 1000.0),
        int(vn * 100.0),
        int(ve * 100.0),
        int(vd * 100.0),
        int((math.degrees(yaw) % 360.0) * 100.0),
    )


def local_position_ned(v: SimVehicle) -> mav.MAVLink_message | None:
    if v.origin is None:
        return None
    x, y, z = v.local_position_m()
    vn, ve, vd = v.estimate.velocity_ned_m_s
    return mav.MAVLink_local_position_ned_message(_ms(v), x, y, z, vn, ve, vd)


def attitude(v: SimVehicle) -> mav.MAVLink_message:
    r, p, y = quat_to_euler(v.estimate.quaternion)
    wx, wy, wz = v.estimate.angular_velocity_body_rad_s
    return mav.MAVLink_attitude_message(_ms(v), r, p, y, wx, wy, wz)


def attitude_quaternion(v: SimVehicle) -> mav.MAVLink_message:
    w, x, y, z = v.estimate.quaternion
    wx, wy, wz = v.estimate.angular_velocity_body_rad_s
    return mav.MAVLink_attitude_quaternion_message(
        _ms(v), w, x, y, z, wx, wy, wz, [0.0, 0.0, 0.0, 0.0]
    )


def home_position(v: SimVehicle) -> mav.MAVLink_message | None:
    home = v.home_geo()
    if home is None or v.origin is None or v.home is None:
        return None
    n, e = v.origin.project(home.lat, home.lon)
    z = v.origin.ref_alt_amsl_m - home.alt_amsl
    yaw = v.home.yaw_rad
    q = [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
    return mav.MAVLink_home_position_message(
        int(home.lat * 1e7),
        int(home.lon * 1e7),
        int(home.alt_amsl * 1000.0),
        n,
        e,
        z,
        q,
        0.0,
        0.0,
        0.0,
        _us(v),
    )


def extended_sys_state(v: SimVehicle) -> mav.MAVLink_message:
    if v.commander.landed:
        state = mav.MAV_LANDED_STATE_ON_GROUND
    elif v.commander.nav_state.is_auto and v.nav.kind is SetpointKind.TAKEOFF:
        state = mav.MAV_LANDED_STATE_TAKEOFF
    elif v.commander.nav_state.is_auto and v.nav.kind is SetpointKind.LAND:
        state = mav.MAV_LANDED_STATE_LANDING
    else:
        state = mav.MAV_LANDED_STATE_IN_AIR
    return mav.MAVLink_extended_sys_state_message(mav.MAV_VTOL_STATE_UNDEFINED, state)


def distance_sensor(v: SimVehicle) -> mav.MAVLink_message:
    r = v.range
    n = v.setup.noise
    return mav.MAVLink_distance_sensor_message(
        _ms(v),
        int(n.rangefinder_min_m * 100.0),
        int(n.rangefinder_max_m * 100.0),
        int(round(r.distance_m * 100.0)),
        mav.MAV_DISTANCE_SENSOR_LASER,
        0,
        mav.MAV_SENSOR_ROTATION_PITCH_270,
        0,
        0.0,
        0.0,
        [0.0, 0.0, 0.0, 0.0],
        r.signal_quality,
    )


def altitude(v: SimVehicle) -> mav.MAVLink_message | None:
    if not v.estimate.valid:
        return None
    amsl = v.estimated_geo().alt_amsl
    home_alt = v.home.alt_amsl if v.home else amsl
    local = -v.local_position_m()[2]
    clearance = v.range.distance_m if v.range.valid else float("nan")
    return mav.MAVLink_altitude_message(
        _us(v), amsl, amsl, local, amsl - home_alt, local, clearance
    )


def vfr_hud(v: SimVehicle) -> mav.MAVLink_message:
    vn, ve, vd = v.estimate.velocity_ned_m_s
    geo = v.estimated_geo()
    yaw = quat_to_euler(v.estimate.quaternion)[2]
    throttle = int(round(v.mc.thrust_fraction * 100.0)) if v.commander.armed else 0
    return mav.MAVLink_vfr_hud_message(
        0.0, math.hypot(vn, ve), int(math.degrees(yaw) % 360.0), throttle, geo.alt_amsl, -vd
    )


def system_time(v: SimVehicle) -> mav.MAVLink_message:
    return mav.MAVLink_system_time_message(0, _ms(v))


BUILDERS: dict[str, Builder] = {
    "SYS_STATUS": sys_status,
    "BATTERY_STATUS": battery_status,
    "GPS_RAW_INT": gps_raw_int,
    "GLOBAL_POSITION_INT": global_position_int,
    "LOCAL_POSITION_NED": local_position_ned,
    "ATTITUDE": attitude,
    "ATTITUDE_QUATERNION": attitude_quaternion,
    "HOME_POSITION": home_position,
    "EXTENDED_SYS_STATE": extended_sys_state,
    "DISTANCE_SENSOR": distance_sensor,
    "ALTITUDE": altitude,
    "VFR_HUD": vfr_hud,
    "SYSTEM_TIME": system_time,
    "OBSTACLE_DISTANCE": obstacle_distance,
    **status_streams.BUILDERS,
}
NAMES_BY_ID = {getattr(mav, f"MAVLINK_MSG_ID_{name}"): name for name in BUILDERS}


class Schedule:
    """Per-link stream timing in simulated seconds."""

    def __init__(self, mode: str) -> None:
        self.defaults = dict(ONBOARD_RATES_HZ if mode == "onboard" else NORMAL_RATES_HZ)
        self.rates = dict(self.defaults)
        self._next: dict[str, float] = {}
        self._next_heartbeat = 0.0

    def set_interval(self, msg_id: int, interval_us: float) -> bool:
        """SET_MESSAGE_INTERVAL: False (FAILED) for HEARTBEAT and messages PX4 has no stream for."""
        name = NAMES_BY_ID.get(msg_id)
        if name is None:
            return False
        if interval_us < -1e-5:
            self.rates[name] = 0.0
        elif interval_us > 1e-5:
            self.rates[name] = 1e6 / interval_us
        else:
            self.rates[name] = self.defaults.get(name, 0.0)
        self._next.pop(name, None)
        return True

    def interval_us(self, msg_id: int) -> int:
        name = NAMES_BY_ID.get(msg_id)
        if msg_id == mav.MAVLINK_MSG_ID_HEARTBEAT:
            return 1_000_000
        rate = self.rates.get(name, 0.0) if name else 0.0
        return int(1e6 / rate) if rate > 0 else -1

    def due(self, now_s: float) -> list[str]:
        out = []
        if now_s >= self._next_heartbeat:
            out.append("HEARTBEAT")
            self._next_heartbeat = max(self._next_heartbeat + 1.0, now_s)
        for name, rate in self.rates.items():
            if rate <= 0.0:
                continue
            nxt = self._next.get(name, 0.0)
            if now_s >= nxt:
                out.append(name)
                period = 1.0 / rate
                self._next[name] = nxt + period if now_s - nxt < period else now_s + period
        return out
