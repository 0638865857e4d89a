"""The rest of what PX4 streams by default on its onboard (API) link.

Messages a mission computer does not need but a real PX4 sends anyway
(``Mavlink::configure_streams_to_default``, MAVLINK_MODE_ONBOARD): the
estimator's health, raw IMU and pressure, odometry, the controllers' targets,
motor outputs, Remote ID, TIMESYNC and PING. A client that misbehaves when they
arrive (a parser, a queue that fills, a MAVSDK plugin that reacts to them)
misbehaves on the simulator as on PX4. Values follow the simulated state: the
estimate, the true accelerations as the IMU feels them, the controller's setpoint.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import common as mav

from drone_agent.sim.rotation import quat_to_mat

if TYPE_CHECKING:
    from drone_agent.sim.vehicle import SimVehicle

GRAVITY_M_S2 = 9.80665
SEA_LEVEL_HPA = 1013.25
MOTORS = 6  # the hexacopter's outputs on MAIN 1-6
#: ESTIMATOR_STATUS flags of a healthy EKF2 with GPS: attitude, horizontal and vertical
#: velocity, relative and absolute horizontal position, absolute vertical position, constant
#: position mode off, predicted positions good.
_EKF_OK = (
    mav.ESTIMATOR_ATTITUDE
    | mav.ESTIMATOR_VELOCITY_HORIZ
    | mav.ESTIMATOR_VELOCITY_VERT
    | mav.ESTIMATOR_POS_HORIZ_REL
    | mav.ESTIMATOR_POS_HORIZ_ABS
    | mav.ESTIMATOR_POS_VERT_ABS
    | mav.ESTIMATOR_PRED_POS_HORIZ_REL
    | mav.ESTIMATOR_PRED_POS_HORIZ_ABS
)

RATES_HZ = {
    "TIMESYNC": 10.0,
    "HIGHRES_IMU": 50.0,
    "ODOMETRY": 30.0,
    "ATTITUDE_TARGET": 10.0,
    "ESTIMATOR_STATUS": 1.0,
    "OPEN_DRONE_ID_LOCATION": 1.0,
    "OPEN_DRONE_ID_SYSTEM": 1.0,
    "PING": 1.0,
    "POSITION_TARGET_LOCAL_NED": 10.0,
    "SCALED_PRESSURE": 1.0,
    "SERVO_OUTPUT_RAW": 10.0,
    "VIBRATION": 0.5,
}


def _ms(v: SimVehicle) -> int:
    return int(v.time_s * 1000.0) & 0xFFFFFFFF


def _us(v: SimVehicle) -> int:
    return int(v.time_s * 1e6)


def _pressure_hpa(alt_amsl_m: float) -> float:
    """ISA pressure at an altitude (the barometer PX4's SIH simulates)."""
    return SEA_LEVEL_HPA * (1.0 - 2.25577e-5 * alt_amsl_m) ** 5.25588


def _specific_force_body(v: SimVehicle) -> tuple[float, float, float]:
    """What an accelerometer reads: the acceleration minus gravity, in the body frame."""
    s = v.mc.state
    an, ae, ad = s.acceleration_ned_m_s2
    if s.on_ground and not v.commander.armed:
        an, ae, ad = 0.0, 0.0, 0.0
    f = (an, ae, ad - GRAVITY_M_S2)
    r = quat_to_mat(s.quaternion)  # body -> NED
    return tuple(float(sum(r[i][j] * f[i] for i in range(3))) for j in range(3))  # type: ignore[return-value]


def highres_imu(v: SimVehicle) -> mav.MAVLink_message:
    ax, ay, az = _specific_force_body(v)
    gx, gy, gz = v.mc.state.angular_velocity_body_rad_s
    amsl = v.world.ground_alt_amsl - v.mc.state.position_ned_m[2]
    press = _pressure_hpa(amsl)
    return mav.MAVLink_highres_imu_message(
        _us(v), ax, ay, az, gx, gy, gz, 0.21, 0.01, 0.42, press, 0.0, amsl, 25.0, 0x1FFF, 0
    )


def scaled_pressure(v: SimVehicle) -> mav.MAVLink_message:
    amsl = v.world.ground_alt_amsl - v.mc.state.position_ned_m[2]
    return mav.MAVLink_scaled_pressure_message(_ms(v), _pressure_hpa(amsl), 0.0, 2500, 0)


def vibration(v: SimVehicle) -> mav.MAVLink_message:
    return mav.MAVLink_vibration_message(_us(v), 0.0, 0.0, 0.0, 0, 0, 0)


def estimator_status(v: SimVehicle) -> mav.MAVLink_message | None:
    if not v.estimate.valid:
        return mav.MAVLink_estimator_status_message(
            _us(v), mav.ESTIMATOR_ATTITUDE, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        )
    f = v.gps_fix
    return mav.MAVLink_estimator_status_message(
        _us(v), _EKF_OK, 0.02, 0.05, 0.05, 0.02, 0.0, 0.0, f.eph_m, f.epv_m
    )


def odometry(v: SimVehicle) -> mav.MAVLink_message | None:
    if v.origin is None:
        return None
    x, y, z = v.local_position_m()
    w, qx, qy, qz = v.estimate.quaternion
    vn, ve, vd = v.estimate.velocity_ned_m_s
    # PX4 sends the velocity in the body frame (MAV_FRAME_BODY_FRD) with the local NED pose.
    r = quat_to_mat(v.estimate.quaternion)
    vb = [sum(r[i][j] * (vn, ve, vd)[i] for i in range(3)) for j in range(3)]
    wx, wy, wz = v.estimate.angular_velocity_body_rad_s
    nan21 = [math.nan] * 21
    return mav.MAVLink_odometry_message(
        _us(v), mav.MAV_FRAME_LOCAL_NED, mav.MAV_FRAME_BODY_FRD, x, y, z, [w, qx, qy, qz],
        vb[0], vb[1], vb[2], wx, wy, wz, nan21, nan21, 0, mav.MAV_ESTIMATOR_TYPE_AUTOPILOT, 100,
    )  # fmt: skip


def attitude_target(v: SimVehicle) -> mav.MAVLink_message:
    w, x, y, z = v.estimate.quaternion  # the attitude controller tracks closely: its target
    thrust = v.mc.thrust_fraction if v.commander.armed else 0.0
    return mav.MAVLink_attitude_target_message(_ms(v), 0, [w, x, y, z], 0.0, 0.0, 0.0, thrust)


def position_target_local_ned(v: SimVehicle) -> mav.MAVLink_message | None:
    sp = v.mc.setpoint
    if not v.commander.armed or sp is None:
        return None
    (px, py, pz), (vx, vy, vz) = sp.position_ned_m, sp.velocity_ned_m_s
    return mav.MAVLink_position_target_local_ned_message(
        _ms(v), mav.MAV_FRAME_LOCAL_NED, 0, px, py, pz, vx, vy, vz,
        math.nan, math.nan, math.nan, sp.yaw_rad, sp.yaw_rate_rad_s,
    )  # fmt: skip


def servo_output_raw(v: SimVehicle) -> mav.MAVLink_message:
    armed = v.commander.armed
    pwm = int(1000 + 1000 * v.mc.thrust_fraction) if armed else 900  # PWM_MAIN_DISn
    outputs = [pwm] * MOTORS + [0] * (16 - MOTORS)
    return mav.MAVLink_servo_output_raw_message(_us(v) & 0xFFFFFFFF, 0, *outputs)


def _uas_id() -> bytes:
    return b"SKYDROP-SIM".ljust(20, b"\0")


def open_drone_id_location(v: SimVehicle) -> mav.MAVLink_message | None:
    if not v.estimate.valid:
        return None
    geo = v.estimated_geo()
    vn, ve, vd = v.estimate.velocity_ned_m_s
    status = mav.MAV_ODID_STATUS_AIRBORNE if not v.commander.landed else mav.MAV_ODID_STATUS_GROUND
    speed = math.hypot(vn, ve)
    # cdeg, 36100 unknown; speeds in cm/s
    direction = int(math.degrees(math.atan2(ve, vn)) % 360.0 * 100) if speed > 0.1 else 36100
    height = geo.alt_amsl - (v.home.alt_amsl if v.home else geo.alt_amsl)
    seconds_in_hour = (v.time_s % 3600.0) if v.time_s > 0 else 0.0
    return mav.MAVLink_open_drone_id_location_message(
        0, 0, list(_uas_id()), status, direction, int(speed * 100), int(-vd * 100),
        int(geo.lat * 1e7), int(geo.lon * 1e7), geo.alt_amsl, geo.alt_amsl,
        mav.MAV_ODID_HEIGHT_REF_OVER_TAKEOFF, height,
        mav.MAV_ODID_HOR_ACC_3_METER, mav.MAV_ODID_VER_ACC_3_METER, mav.MAV_ODID_VER_ACC_3_METER,
        mav.MAV_ODID_SPEED_ACC_1_METERS_PER_SECOND, seconds_in_hour, mav.MAV_ODID_TIME_ACC_1_0_SECOND,
    )  # fmt: skip


def open_drone_id_system(v: SimVehicle) -> mav.MAVLink_message:
    home = v.home_geo()
    lat, lon, alt = (home.lat, home.lon, home.alt_amsl) if home else (0.0, 0.0, -1000.0)
    return mav.MAVLink_open_drone_id_system_message(
        0, 0, list(_uas_id()), mav.MAV_ODID_OPERATOR_LOCATION_TYPE_TAKEOFF,
        mav.MAV_ODID_CLASSIFICATION_TYPE_EU, int(lat * 1e7), int(lon * 1e7), 1, 0, -1000.0,
        -1000.0, mav.MAV_ODID_CATEGORY_EU_UNDECLARED, mav.MAV_ODID_CLASS_EU_UNDECLARED, alt, 0,
    )  # fmt: skip


def timesync(v: SimVehicle) -> mav.MAVLink_message:
    """PX4's own time-sync request: tc1 0, ts1 its clock in ns (a client answers it)."""
    return mav.MAVLink_timesync_message(0, int(v.time_s * 1e9))


def ping(v: SimVehicle) -> mav.MAVLink_message:
    """PX4's 1 Hz ping to every system: the sequence counts its seconds."""
    return mav.MAVLink_ping_message(_us(v), int(v.time_s) & 0xFFFFFFFF, 0, 0)


BUILDERS = {
    "TIMESYNC": timesync,
    "HIGHRES_IMU": highres_imu,
    "ODOMETRY": odometry,
    "ATTITUDE_TARGET": attitude_target,
    "ESTIMATOR_STATUS": estimator_status,
    "OPEN_DRONE_ID_LOCATION": open_drone_id_location,
    "OPEN_DRONE_ID_SYSTEM": open_drone_id_system,
    "PING": ping,
    "POSITION_TARGET_LOCAL_NED": position_target_local_ned,
    "SCALED_PRESSURE": scaled_pressure,
    "SERVO_OUTPUT_RAW": servo_output_raw,
    "VIBRATION": vibration,
}
