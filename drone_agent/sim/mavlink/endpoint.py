"""The vehicle's MAVLink endpoint: every link's streams, and what arrives on any of them.

Handled as PX4 1.15 handles them:

* COMMAND_LONG / COMMAND_INT: message requests here (REQUEST_MESSAGE incl.
  AUTOPILOT_VERSION, REQUEST_AUTOPILOT_CAPABILITIES, GET_HOME_POSITION,
  SET/GET_MESSAGE_INTERVAL), the rest by ``autopilot.commands``; COMMAND_ACK
  goes back on the link it came from.
* PARAM_REQUEST_LIST / PARAM_REQUEST_READ / PARAM_SET (``autopilot.params``).
* the mission protocol (``mission_protocol``), one per link.
* SET_POSITION_TARGET_LOCAL_NED / SET_POSITION_TARGET_GLOBAL_INT: offboard setpoints.
* HEARTBEAT, TIMESYNC, SYSTEM_TIME and anything else: answered or ignored.

Messages addressed to another system are ignored; STATUSTEXT and late
COMMAND_ACKs go out on every link, as PX4's uORB-fed streams do.
"""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import common as mav

from drone_agent.sim.autopilot.navigator import OffboardTarget
from drone_agent.sim.autopilot.params import encode_value
from drone_agent.sim.mavlink.link import LinkConfig, MavlinkLink
from drone_agent.sim.mavlink.mission_protocol import MissionProtocol
from drone_agent.sim.mavlink.streams import BUILDERS, NAMES_BY_ID, Schedule, heartbeat
from drone_agent.sim.vehicle import SimVehicle

#: AUTOPILOT_VERSION.capabilities as PX4 SITL 1.15 reports it (0xE8FF): MISSION_FLOAT/INT,
#: PARAM_FLOAT, COMMAND_INT, PARAM_ENCODE_BYTEWISE, FTP, SET_ATTITUDE_TARGET,
#: SET_POSITION_TARGET_LOCAL_NED, FLIGHT_TERMINATION, MAVLINK2, MISSION_FENCE, MISSION_RALLY.
PX4_CAPABILITIES = 59647
PX4_VERSION = (1 << 24) | (15 << 16) | (0 << 8) | 255  # 1.15.0 official
_POS_IGNORE = 0b111
_VEL_IGNORE = 0b111000
_YAW_IGNORE = 1 << 10
_YAW_RATE_IGNORE = 1 << 11


class MavlinkEndpoint:
    def __init__(self, vehicle: SimVehicle, links: list[LinkConfig]) -> None:
        self.v = vehicle
        self.system_id = int(vehicle.params["MAV_SYS_ID"])
        self.links = [MavlinkLink(cfg, self.system_id, self._on_message) for cfg in links]
        self._schedules = {id(link): Schedule(link.config.mode) for link in self.links}
        self._missions = {id(link): MissionProtocol(vehicle, link) for link in self.links}
        self._text_id = 0  # STATUSTEXT.id of the next text, as PX4 counts them from 0

    async def open(self) -> None:
        for link in self.links:
            await link.open()

    def close(self) -> None:
        for link in self.links:
            link.close()

    # ----------------------------------------------------------------- outgoing

    def _statustext(self, severity: int, text: str) -> list[mav.MAVLink_statustext_message]:
        """A text as PX4's STATUSTEXT stream sends it: every text a new ``id``, one longer than the
        field's 50 bytes in 50-byte chunks counted by ``chunk_seq`` (MAVSDK joins them)."""
        text_id, self._text_id = self._text_id, (self._text_id + 1) % 65536
        data = text.encode()
        return [
            mav.MAVLink_statustext_message(severity, data[i : i + 50], text_id, seq)
            for seq, i in enumerate(range(0, max(len(data), 1), 50))
        ]

    def tick(self) -> None:
        """Send what is due at the vehicle's current (simulated) time."""
        v = self.v
        now = v.time_s
        texts = list(v.texts)
        v.texts.clear()
        acks = list(v.acks)
        v.acks.clear()
        chunked = [self._statustext(severity, text) for severity, text in texts]
        for link in self.links:
            for chunks in chunked:
                for chunk in chunks:
                    link.send(chunk)
            for ack in acks:
                if ack.target_system == 0:
                    continue  # answers to the vehicle's own commands (a mission's DO_GRIPPER) stay on board
                link.send(
                    mav.MAVLink_command_ack_message(
                        ack.command,
                        ack.result,
                        ack.progress,
                        0,
                        ack.target_system,
                        ack.target_component,
                    )
                )
            for name in self._schedules[id(link)].due(now):
                msg = heartbeat(v) if name == "HEARTBEAT" else BUILDERS[name](v)
                if msg is not None:
                    link.send(msg)
            self._missions[id(link)].tick(now)

    # ----------------------------------------------------------------- incoming

    def _for_us(self, msg: mav.MAVLink_message) -> bool:
        target = getattr(msg, "target_system", 0)
        return target in (0, self.system_id)

    def _on_message(self, link: MavlinkLink, msg: mav.MAVLink_message) -> None:
        t = msg.get_type()
        if not self._for_us(msg):
            return
        if t in ("COMMAND_LONG", "COMMAND_INT"):
            self._on_command(link, msg, t == "COMMAND_INT")
        elif t.startswith("PARAM_"):
            self._on_param(link, msg)
        elif t.startswith("MISSION_"):
            self._missions[id(link)].handle(msg)
        elif t in ("SET_POSITION_TARGET_LOCAL_NED", "SET_POSITION_TARGET_GLOBAL_INT"):
            self._on_setpoint(msg, t == "SET_POSITION_TARGET_GLOBAL_INT")
        elif t == "TIMESYNC" and msg.tc1 == 0:
            link.send(mav.MAVLink_timesync_message(int(self.v.time_s * 1e9), msg.ts1))

    def _on_command(self, link: MavlinkLink, msg: mav.MAVLink_message, is_int: bool) -> None:
        if getattr(msg, "target_component", 0) not in (0, mav.MAV_COMP_ID_AUTOPILOT1):
            return
        p = [msg.param1, msg.param2, msg.param3, msg.param4]
        p += [float(msg.x), float(msg.y), msg.z] if is_int else [msg.param5, msg.param6, msg.param7]
        source = (msg.get_srcSystem(), msg.get_srcComponent())
        c = msg.command
        result = self._message_request(link, c, p)
        if result is None:
            # Autopilot answers travel through uORB in PX4 and go out on every link.
            self.v.acks.extend(self.v.command(c, tuple(p), source, msg.frame if is_int else None))
            return
        ack = mav.MAVLink_command_ack_message(c, result, 0, 0, source[0], source[1])
        link.send(ack)  # the MAVLink module's own answers: on the asking link only

    def _message_request(self, link: MavlinkLink, c: int, p: list[float]) -> int | None:
        """Commands the MAVLink module answers itself; None: not one of them."""
        if c in (
            mav.MAV_CMD_REQUEST_MESSAGE,
            mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES,
            mav.MAV_CMD_GET_HOME_POSITION,
        ):
            msg_id = {
                mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION,
                mav.MAV_CMD_GET_HOME_POSITION: mav.MAVLINK_MSG_ID_HOME_POSITION,
            }.get(c, int(p[0]) if math.isfinite(p[0]) else -1)
            out = self._build(msg_id)
            if out is None:
                return mav.MAV_RESULT_DENIED
            link.send(out)
            return mav.MAV_RESULT_ACCEPTED
        schedule = self._schedules[id(link)]
        if c == mav.MAV_CMD_SET_MESSAGE_INTERVAL:
            ok = (
                math.isfinite(p[0])
                and int(p[0]) != mav.MAVLINK_MSG_ID_HEARTBEAT
                and schedule.set_interval(int(p[0]), p[1])
            )
            return mav.MAV_RESULT_ACCEPTED if ok else mav.MAV_RESULT_FAILED
        if c == mav.MAV_CMD_GET_MESSAGE_INTERVAL:
            msg_id = int(p[0]) if math.isfinite(p[0]) else 0
            link.send(mav.MAVLink_message_interval_message(msg_id, schedule.interval_us(msg_id)))
            return mav.MAV_RESULT_ACCEPTED
        return None

    def _build(self, msg_id: int) -> mav.MAVLink_message | None:
        if msg_id == mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            custom = [0, 0, 0, 0, 0x53, 0x4B, 0x59, 0x44]  # "SKYD": a git hash PX4 would put here
            return mav.MAVLink_autopilot_version_message(
                PX4_CAPABILITIES,
                PX4_VERSION,
                PX4_VERSION,
                0x06000000,
                1,
                custom,
                custom,
                [0] * 8,
                0,
                0,
                0x534B5944_00000000 | self.system_id,
                [0] * 18,
            )
        if msg_id == mav.MAVLINK_MSG_ID_HEARTBEAT:
            return heartbeat(self.v)
        name = NAMES_BY_ID.get(msg_id)
        return BUILDERS[name](self.v) if name else None

    def _on_param(self, link: MavlinkLink, msg: mav.MAVLink_message) -> None:
        t = msg.get_type()
        params = self.v.params
        if t == "PARAM_REQUEST_LIST":
            for i in range(len(params)):
                self._send_param(link, params.name_at(i) or "")
        elif t == "PARAM_REQUEST_READ":
            name = (
                params.name_at(msg.param_index)
                if msg.param_index >= 0
                else _param_name(msg.param_id)
            )
            if name and name in params:
                self._send_param(link, name)
        elif t == "PARAM_SET":
            update = params.set(_param_name(msg.param_id), msg.param_value, msg.param_type)
            if update is None:
                return  # PX4: unknown name or wrong type -> no answer
            for name, value in update.echoes:
                self._send_param(link, name, value)
            for text in update.warnings:
                self.v.say(mav.MAV_SEVERITY_CRITICAL, text)

    def _send_param(self, link: MavlinkLink, name: str, value: float | None = None) -> None:
        params = self.v.params
        ptype = params.type_of(name)
        wire = encode_value(params[name] if value is None else value, ptype)
        link.send(
            mav.MAVLink_param_value_message(
                name.encode(), wire, int(ptype), len(params), params.index_of(name)
            )
        )

    def _on_setpoint(self, msg: mav.MAVLink_message, is_global: bool) -> None:
        v = self.v
        mask = msg.type_mask
        pos_used = mask & _POS_IGNORE != _POS_IGNORE
        vel_used = mask & _VEL_IGNORE != _VEL_IGNORE
        if not (pos_used or vel_used):
            return  # acceleration/attitude-only setpoints: not flown by the simulator
        nan = math.nan
        vel = (msg.vx, msg.vy, msg.vz) if vel_used else (nan, nan, nan)
        pos = (nan, nan, nan)
        est_yaw = v.context().yaw_rad
        if is_global:
            if msg.coordinate_frame not in (
                mav.MAV_FRAME_GLOBAL_INT,
                mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            ):
                return
            if pos_used and v.home is not None:
                n, e = v.world.projection.project(msg.lat_int * 1e-7, msg.lon_int * 1e-7)
                alt = msg.alt + (
                    v.home.alt_amsl
                    if msg.coordinate_frame == mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
                    else 0.0
                )
                pos = (n, e, v.world.ground_alt_amsl - alt)
        else:
            frame = msg.coordinate_frame
            if frame not in (mav.MAV_FRAME_LOCAL_NED, mav.MAV_FRAME_BODY_NED):
                return
            if frame == mav.MAV_FRAME_BODY_NED and vel_used:
                c, s = math.cos(est_yaw), math.sin(est_yaw)
                vel = (c * msg.vx - s * msg.vy, s * msg.vx + c * msg.vy, msg.vz)
            if pos_used:
                pos = v.local_to_world_m(msg.x, msg.y, msg.z)
        yaw = msg.yaw if not mask & _YAW_IGNORE else nan
        yaw_rate = msg.yaw_rate if not mask & _YAW_RATE_IGNORE else nan
        v.nav.offboard = OffboardTarget(pos, vel, yaw, yaw_rate)
        v.commander.offboard_last_s = v.time_s


def _param_name(raw: str | bytes) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", errors="replace")
    return raw.split("\x00", 1)[0]
