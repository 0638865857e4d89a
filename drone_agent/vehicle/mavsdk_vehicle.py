"""The vehicle adapter over MAVSDK 4 (the native asyncio binding, no mavsdk_server).

Streams (position, home, landed state, armed, flight mode, battery, GPS,
velocity, attitude, heading, range finder, mission progress, connection)
each run in one task and fold into the cached ``VehicleState``. Commands
run MAVSDK's blocking calls (the binding offloads them to a thread) under a
timeout and turn ``MavsdkError`` into a failed ``Result``.

Missions go through ``mission_raw`` in ``MAV_FRAME_GLOBAL_INT`` so altitudes
stay AMSL (MAVSDK's ``mission`` plugin only knows altitudes relative to
home). PX4 facts handled here: right after the first mission upload since
boot PX4 can refuse the switch to mission mode although ``start_mission``
reports success, so the mode is checked and the start retried; offboard needs
a setpoint before the switch, so a zero velocity is set first.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import math
from collections.abc import AsyncIterator, Awaitable, Callable, Sequence
from dataclasses import replace
from typing import Any

import structlog
from mavsdk.asyncio import ComponentType, Configuration, Mavsdk, MavsdkError, System
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync
from mavsdk.asyncio.plugins.offboard import OffboardAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
from mavsdk.plugins.mavlink_direct import MavlinkDirect, MavlinkMessage
from mavsdk.plugins.mission_raw import MissionItem as RawItem
from mavsdk.plugins.offboard import VelocityNedYaw
from mavsdk.plugins.telemetry import FixType

from skydrop_contracts.enums import GpsFix
from skydrop_contracts.geo import GeoPoint
from skydrop_contracts.link import FenceZone

from .airspace_link import AirspaceLink
from .base import FlightMode, MissionItem, Result, Vehicle, VehicleState, home_within
from .range_finder import RangeFinderReadings

log = structlog.get_logger(__name__)

MAV_FRAME_GLOBAL_INT = 5
MAV_CMD_DO_GRIPPER = 211
MAV_RESULT_ACCEPTED = 0
MAV_RESULT_IN_PROGRESS = 5
GRIPPER_SENDS = 3  # the command protocol's retransmissions when no answer comes
GRIPPER_RESEND_S = 1.5
COMMAND_TIMEOUT_S = 10.0
UPLOAD_TIMEOUT_S = 30.0
UPLOAD_ATTEMPTS = 3
#: PX4's mission protocol drops a stalled transfer after this long (MAVLINK_MISSION_PROTOCOL_TIMEOUT_DEFAULT).
PX4_MISSION_TIMEOUT_S = 5.0
#: Position, velocity and attitude as often as the landing steps (setpoint_rate_hz), so each
#: control step sees a fresh sample.
STREAM_RATE_HZ = 20.0
#: PX4 streams HOME_POSITION slowly (and on change): how long a new home may take to show.
HOME_CONFIRM_S = 10.0
#: How close the reported home must come to the requested one (PX4 keeps it as float32 metres).
HOME_TOLERANCE_M = 0.5

_FIX = {
    FixType.NO_GPS: GpsFix.NONE,
    FixType.NO_FIX: GpsFix.NONE,
    FixType.FIX_2D: GpsFix.FIX_2D,
    FixType.FIX_3D: GpsFix.FIX_3D,
    FixType.FIX_DGPS: GpsFix.DGPS,
    FixType.RTK_FLOAT: GpsFix.RTK_FLOAT,
    FixType.RTK_FIXED: GpsFix.RTK_FIXED,
}


def to_raw_items(items: Sequence[MissionItem]) -> list[RawItem]:
    """Our AMSL mission items as MAVLink MISSION_ITEM_INT (degE7, metres AMSL)."""
    return [
        RawItem(
            seq=i,
            frame=MAV_FRAME_GLOBAL_INT,
            command=int(item.command),
            current=1 if i == 0 else 0,
            autocontinue=1,
            param1=0.0,  # hold time (waypoint) / pitch (take-off)
            param2=item.acceptance_radius_m if item.command == 16 else 0.0,
            param3=0.0,
            param4=math.nan,  # yaw: keep the autopilot's choice
            x=round(item.point.lat * 1e7),
            y=round(item.point.lon * 1e7),
            z=float(item.point.alt_amsl),
            mission_type=0,
        )
        for i, item in enumerate(items)
    ]


class MavsdkVehicle(Vehicle):
    def __init__(
        self,
        url: str,
        *,
        discover_timeout_s: float = 10.0,
        mode_switch_retries: int = 5,
        mode_switch_wait_s: float = 1.0,
        release_timeout_s: float = 5.0,
    ) -> None:
        self._url = url
        self._discover_timeout_s = discover_timeout_s
        self._retries = mode_switch_retries
        self._mode_wait_s = mode_switch_wait_s
        self._mavsdk: Mavsdk | None = None
        self._state = VehicleState()
        self._ranges = RangeFinderReadings()
        self._tasks: list[asyncio.Task[None]] = []
        self._mode_changed = asyncio.Event()
        self._release_timeout_s = release_timeout_s
        self._acks: asyncio.Queue[dict[str, Any]] | None = None
        self._ack_handle: Any = None
        self._reached_handle: Any = None
        self._airspace: AirspaceLink | None = None
        self._progress = (0, 0)  # MISSION_CURRENT as MAVSDK reports it: (item, count)
        self._mission_finished = False
        self._system_id = 1

    def state(self) -> VehicleState:
        return self._state

    # ----------------------------------------------------------------- connection

    async def connect(self) -> Result:
        if self._mavsdk is None:
            self._mavsdk = Mavsdk(
                Configuration.create_with_component_type(ComponentType.COMPANION_COMPUTER)
            )
            try:
                await self._mavsdk.add_any_connection(self._url)
            except MavsdkError as exc:
                self._mavsdk.destroy()
                self._mavsdk = None
                return Result.failure(f"cannot open {self._url}: {exc}")
        system = await self._mavsdk.first_autopilot(self._discover_timeout_s)
        if system is None:
            return Result.failure(
                f"no autopilot on {self._url} within {self._discover_timeout_s:.0f} s"
            )
        self._bind(system)
        return Result.success()

    def _bind(self, system: System) -> None:
        self._telemetry = TelemetryAsync(system)
        self._action = ActionAsync(system)
        self._mission = MissionRawAsync(system)
        self._offboard = OffboardAsync(system)
        self._direct = MavlinkDirect(system._system)
        self._system_id = system._system.get_system_id()
        loop = asyncio.get_running_loop()

        def on_ack(message: Any, _user_data: Any) -> None:  # MAVSDK's thread
            loop.call_soon_threadsafe(self._queue_ack, message.fields_json)

        self._ack_handle = self._direct.subscribe_message("COMMAND_ACK", on_ack)

        def on_reached(message: Any, _user_data: Any) -> None:  # MAVSDK's thread
            loop.call_soon_threadsafe(self._on_item_reached, message.fields_json)

        self._reached_handle = self._direct.subscribe_message("MISSION_ITEM_REACHED", on_reached)
        self._update(connected=True)
        t = self._telemetry
        self._airspace = AirspaceLink(system, t, self._direct, self._update)
        streams: list[tuple[Callable[[], AsyncIterator[Any]], Callable[[Any], None]]] = [
            (system.is_connected_state, lambda c: self._update(connected=bool(c))),
            (t.subscribe_position, self._on_position),
            (t.subscribe_home, self._on_home),
            (t.subscribe_in_air, lambda v: self._update(in_air=bool(v), landed_known=True)),
            (t.subscribe_armed, lambda v: self._update(armed=bool(v))),
            (t.subscribe_flight_mode, self._on_flight_mode),
            (t.subscribe_battery, self._on_battery),
            (
                t.subscribe_gps_info,
                lambda g: self._update(
                    gps_fix=_FIX.get(g.fix_type, GpsFix.NONE), gps_satellites=int(g.num_satellites)
                ),
            ),
            (
                # LOCAL_POSITION_NED's float velocity: velocity_ned comes from GLOBAL_POSITION_INT
                # in whole cm/s, truncated, and the landing's odometry integrates it.
                t.subscribe_position_velocity_ned,
                lambda pv: self._update(
                    vel_ned_m_s=(pv.velocity.north_m_s, pv.velocity.east_m_s, pv.velocity.down_m_s)
                ),
            ),
            (
                t.subscribe_attitude_euler,
                lambda a: self._update(
                    attitude_rpy_rad=(
                        math.radians(a.roll_deg),
                        math.radians(a.pitch_deg),
                        math.radians(a.yaw_deg),
                    ),
                    time_boot_s=a.timestamp_us / 1e6 if a.timestamp_us else None,
                ),
            ),
            (t.subscribe_heading, lambda h: self._update(heading_rad=math.radians(h.heading_deg))),
            (t.subscribe_distance_sensor, self._on_distance),
            (self._mission.subscribe_mission_progress, self._on_progress),
            *self._airspace.streams(),
        ]
        self._tasks = [
            asyncio.create_task(self._follow(open_stream, apply)) for open_stream, apply in streams
        ]
        self._tasks.append(asyncio.create_task(self._set_rates()))
        self._tasks.append(asyncio.create_task(self._learn_mission()))

    async def _follow(
        self, open_stream: Callable[[], AsyncIterator[Any]], apply: Callable[[Any], None]
    ) -> None:
        async for value in open_stream():
            try:
                apply(value)
            except (TypeError, ValueError) as exc:  # one bad sample must not end the stream
                log.warning("bad telemetry sample", error=str(exc))

    async def _set_rates(self) -> None:
        t = self._telemetry
        for setter in (
            t.set_rate_position,
            t.set_rate_position_velocity_ned,
            t.set_rate_attitude_euler,
            t.set_rate_distance_sensor,
        ):
            with contextlib.suppress(MavsdkError):
                await setter(STREAM_RATE_HZ)

    async def _learn_mission(self) -> None:
        """Download the mission on board: after an agent restart it is the only way to know its length."""
        with contextlib.suppress(MavsdkError, TimeoutError):
            async with asyncio.timeout(UPLOAD_TIMEOUT_S):
                items = await self._mission.download_mission()
            if self._progress[1] == 0:
                self._progress = (self._progress[0], len(items))
                self._refresh_progress()

    def _on_progress(self, p: Any) -> None:
        self._progress = (int(p.current), int(p.total))
        self._refresh_progress()

    def _on_item_reached(self, fields_json: str) -> None:
        """PX4 keeps MISSION_CURRENT on the last item once the mission is done (and loiters):
        only MISSION_ITEM_REACHED of that item says it was reached."""
        with contextlib.suppress(ValueError, KeyError, TypeError):
            seq = int(json.loads(fields_json)["seq"])
            current, total = self._progress
            if total and seq == total - 1 and current == seq:
                self._mission_finished = True
                self._refresh_progress()

    def _refresh_progress(self) -> None:
        current, total = self._progress
        self._update(
            mission_current=total if self._mission_finished else current, mission_total=total
        )

    def _queue_ack(self, fields_json: str) -> None:
        if self._acks is not None:
            with contextlib.suppress(ValueError):
                self._acks.put_nowait(json.loads(fields_json))

    def _update(self, **changes: Any) -> None:
        self._state = replace(self._state, **changes)

    def _on_position(self, p: Any) -> None:
        if math.isnan(p.latitude_deg) or math.isnan(p.absolute_altitude_m):
            return
        self._update(
            position=GeoPoint(
                lat=p.latitude_deg, lon=p.longitude_deg, alt_amsl=p.absolute_altitude_m
            ),
            alt_rel_m=p.relative_altitude_m,
        )

    def _on_home(self, h: Any) -> None:
        if math.isnan(h.latitude_deg) or math.isnan(h.absolute_altitude_m):
            return
        self._update(
            home=GeoPoint(lat=h.latitude_deg, lon=h.longitude_deg, alt_amsl=h.absolute_altitude_m)
        )

    def _on_flight_mode(self, mode: Any) -> None:
        self._update(flight_mode=FlightMode.__members__.get(mode.name, FlightMode.UNKNOWN))
        self._mode_changed.set()

    def _on_battery(self, b: Any) -> None:
        pct = b.remaining_percent
        self._update(
            battery_v=None if math.isnan(b.voltage_v) else b.voltage_v,
            battery_pct=None if math.isnan(pct) else max(0.0, min(100.0, pct)),
        )

    def _on_distance(self, d: Any) -> None:
        self._update(
            range_m=self._ranges.update(
                d.current_distance_m, d.minimum_distance_m, d.maximum_distance_m
            )
        )

    async def close(self) -> None:
        for task in self._tasks:
            task.cancel()
        await asyncio.gather(*self._tasks, return_exceptions=True)
        self._tasks = []
        for handle in (self._ack_handle, self._reached_handle):
            if handle is not None:
                self._direct.unsubscribe_message(handle)
        self._ack_handle = self._reached_handle = None
        if self._airspace is not None:
            self._airspace.close()
        if self._mavsdk is not None:
            self._mavsdk.destroy()
            self._mavsdk = None
        self._update(connected=False)

    # ----------------------------------------------------------------- commands

    async def _call(
        self, what: str, call: Callable[[], Awaitable[Any]], timeout_s: float = COMMAND_TIMEOUT_S
    ) -> Result:
        if self._mavsdk is None or not self._state.connected:
            return Result.failure(f"{what}: autopilot not connected")
        try:
            async with asyncio.timeout(timeout_s):
                await call()
        except MavsdkError as exc:
            return Result.failure(f"{what}: {exc}")
        except TimeoutError:
            return Result.failure(f"{what}: no answer within {timeout_s:.0f} s")
        return Result.success()

    async def _wait_mode(self, mode: FlightMode, timeout_s: float) -> bool:
        loop = asyncio.get_running_loop()
        deadline = loop.time() + timeout_s
        while self._state.flight_mode is not mode:
            remaining = deadline - loop.time()
            if remaining <= 0:
                return False
            self._mode_changed.clear()
            with contextlib.suppress(TimeoutError):
                async with asyncio.timeout(remaining):
                    await self._mode_changed.wait()
        return True

    async def upload_mission(self, items: Sequence[MissionItem]) -> Result:
        raw = to_raw_items(items)
        result = Result.failure("upload mission: not tried")
        for attempt in range(1, UPLOAD_ATTEMPTS + 1):
            # The mission protocol times out on a busy or lossy link; a fresh transfer usually goes through.
            result = await self._call(
                "upload mission", lambda: self._mission.upload_mission(raw), UPLOAD_TIMEOUT_S
            )
            if result.ok or attempt == UPLOAD_ATTEMPTS:
                break
            log.warning("mission upload failed", attempt=attempt, error=result.message[:200])
            # PX4 still holds the broken transfer open and answers a new MISSION_COUNT with
            # "Busy" (MAV_MISSION_ERROR) until its protocol timeout drops it: wait that out.
            with contextlib.suppress(MavsdkError):
                await self._mission.cancel_mission_upload()
            await asyncio.sleep(PX4_MISSION_TIMEOUT_S + 1.0)
        if result.ok:
            self._progress, self._mission_finished = (0, len(raw)), False
            self._refresh_progress()
        return result

    async def upload_fence(self, zones: Sequence[FenceZone], breach_action: int) -> Result:
        if self._airspace is None or not self._state.connected:
            return Result.failure("upload fence: autopilot not connected")
        return await self._airspace.upload_fence(zones, breach_action)

    async def start_mission(self) -> Result:
        last = Result.failure("start mission: not tried")
        for attempt in range(1, self._retries + 1):
            last = await self._call("start mission", self._mission.start_mission)
            if last.ok and await self._wait_mode(FlightMode.MISSION, self._mode_wait_s):
                return Result.success(f"mission mode after {attempt} attempt(s)")
            log.info(
                "mission mode not reported yet: retrying",
                attempt=attempt,
                mode=self._state.flight_mode,
            )
        return (
            last
            if not last.ok
            else Result.failure(
                f"autopilot stays in {self._state.flight_mode} after {self._retries} starts"
            )
        )

    async def arm(self) -> Result:
        return await self._call("arm", self._action.arm)

    async def disarm(self) -> Result:
        return await self._call("disarm", self._action.disarm)

    async def hold(self) -> Result:
        return await self._call("hold", self._action.hold)

    async def goto(self, point: GeoPoint, yaw_rad: float | None = None) -> Result:
        yaw_deg = math.nan if yaw_rad is None else math.degrees(yaw_rad)
        return await self._call(
            "go to",
            lambda: self._action.goto_location(point.lat, point.lon, point.alt_amsl, yaw_deg),
        )

    async def land(self) -> Result:
        return await self._call("land", self._action.land)

    async def return_to_launch(self) -> Result:
        return await self._call("return to launch", self._action.return_to_launch)

    async def set_home(self, point: GeoPoint) -> Result:
        sent = await self._call(
            "set home",
            lambda: self._action.set_home(False, point.lat, point.lon, point.alt_amsl),
        )
        if not sent.ok:
            return sent
        loop = asyncio.get_running_loop()
        deadline = loop.time() + HOME_CONFIRM_S
        while loop.time() < deadline:
            home = self._state.home
            if home is not None and home_within(home, point, HOME_TOLERANCE_M):
                return Result.success()
            await asyncio.sleep(0.1)
        return Result.failure(
            f"set home: accepted, but the autopilot still reports home at {self._state.home}"
        )

    async def start_offboard(self) -> Result:
        yaw_deg = math.degrees(self._state.heading_rad or 0.0)
        first = await self._call(
            "offboard setpoint",
            lambda: self._offboard.set_velocity_ned(VelocityNedYaw(0.0, 0.0, 0.0, yaw_deg)),
        )
        if not first.ok:
            return first
        result = await self._call("start offboard", self._offboard.start)
        if result.ok and not await self._wait_mode(FlightMode.OFFBOARD, self._mode_wait_s * 2):
            return Result.failure(
                f"autopilot stays in {self._state.flight_mode} after the offboard start"
            )
        return result

    async def set_velocity_ned(
        self, north_m_s: float, east_m_s: float, down_m_s: float, yaw_rad: float
    ) -> Result:
        setpoint = VelocityNedYaw(north_m_s, east_m_s, down_m_s, math.degrees(yaw_rad))
        return await self._call(
            "velocity setpoint", lambda: self._offboard.set_velocity_ned(setpoint)
        )

    async def stop_offboard(self) -> Result:
        return await self._call("stop offboard", self._offboard.stop)

    async def release_payload(self, instance: int) -> Result:
        """MAV_CMD_DO_GRIPPER release; ``ok`` only on the autopilot's final ACCEPTED.

        PX4's payload deliverer answers IN_PROGRESS at once and ACCEPTED when the
        servo has had its time (PD_GRIPPER_TO). MAVSDK's gripper plugin returns on
        the first answer and then crashes on the second (a callback after its
        sync call returned), so the command goes out as a raw COMMAND_LONG and
        its acknowledgements are read from the COMMAND_ACK stream.
        """
        if self._mavsdk is None or not self._state.connected:
            return Result.failure("gripper release: autopilot not connected")
        loop = asyncio.get_running_loop()
        acks: asyncio.Queue[dict[str, Any]] = asyncio.Queue()
        self._acks = acks
        deadline = loop.time() + self._release_timeout_s
        try:
            for confirmation in range(GRIPPER_SENDS):
                await self._send_gripper_command(instance, confirmation)
                resend_at = loop.time() + GRIPPER_RESEND_S
                in_progress = False
                while (
                    wait := min(deadline, resend_at if not in_progress else deadline) - loop.time()
                ) > 0:
                    try:
                        async with asyncio.timeout(wait):
                            ack = await acks.get()
                    except TimeoutError:
                        break
                    if ack.get("command") != MAV_CMD_DO_GRIPPER:
                        continue
                    if ack.get("result") == MAV_RESULT_ACCEPTED:
                        return Result.success("gripper acknowledged the release")
                    if ack.get("result") != MAV_RESULT_IN_PROGRESS:
                        return Result.failure(
                            f"gripper release refused (MAV_RESULT {ack.get('result')})"
                        )
                    in_progress = True
                if loop.time() >= deadline:
                    break
            return Result.failure(
                f"gripper release not acknowledged within {self._release_timeout_s:.0f} s"
            )
        finally:
            self._acks = None

    async def _send_gripper_command(self, instance: int, confirmation: int) -> None:
        target = self._system_id
        fields: dict[str, float] = {
            "target_system": target,
            "target_component": 1,
            "command": MAV_CMD_DO_GRIPPER,
            "confirmation": confirmation,
        }
        fields.update({f"param{i}": 0.0 for i in range(1, 8)})
        fields["param1"] = float(instance)  # param2 = 0: GRIPPER_ACTION_RELEASE
        message = MavlinkMessage(
            message_name="COMMAND_LONG",
            system_id=0,
            component_id=0,
            target_system_id=target,
            target_component_id=1,
            fields_json=json.dumps(fields),
        )
        await asyncio.get_running_loop().run_in_executor(
            None, lambda: self._direct.send_message(message)
        )
