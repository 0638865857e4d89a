"""Phases that fly the uploaded missions: take-off, en route, return take-off, returning.

The autopilot flies the mission itself; these phases start it, watch its
progress (one ``WAYPOINT_REACHED`` event per item) and fire ``AIRBORNE`` and
``ARRIVED``. On ``resume`` they restart the mission where PX4 left it. En route
they also notice an item the vehicle flew past without the autopilot accepting it
(``PassedItemWatch``) and have it flown again, and stop short of an obstacle ahead
(``mission.obstacles``).
"""

from __future__ import annotations

import asyncio
import math
from collections.abc import Sequence

import structlog

from skydrop_contracts.enums import AgentState, EventKind
from skydrop_contracts.geo import distance_m

from ...vehicle.base import FlightMode, MissionItem, NavCommand, Result, VehicleState
from ..context import MissionContext
from ..machine import Trigger
from ..obstacles import stop_for_obstacle
from .base import Phase

log = structlog.get_logger(__name__)

MISSION_MODES = frozenset({FlightMode.MISSION, FlightMode.TAKEOFF})
HOLD_MODES = frozenset({FlightMode.HOLD})
#: How long a started take-off may show disarmed on the ground before it is armed again.
DISARMED_GRACE_S = 2.0
DISARM_RESTARTS = 2
ARMABLE_MODES = frozenset(
    {FlightMode.HOLD, FlightMode.MISSION, FlightMode.READY, FlightMode.TAKEOFF, FlightMode.POSCTL}
)


class _MissionPhase(Phase):
    """Watches mission progress and reports each reached item once."""

    def items(self) -> Sequence[MissionItem]:
        raise NotImplementedError

    async def _start(self) -> Trigger | None:
        result = await self.ctx.command_mode(MISSION_MODES, self.ctx.vehicle.start_mission())
        if not result.ok:
            return await self.failed("start mission", result)
        return None

    async def _report_progress(self) -> bool:
        """Emit reached items; true once the whole mission is flown."""
        st = self.ctx.vehicle.state()
        items = self.items()
        if st.mission_total not in (0, len(items)):
            return False  # progress of another (older) mission; 0: not known yet (after an agent restart)
        reached = self.ctx.notes.reached_item
        for index in range(reached + 1, min(st.mission_current, len(items))):
            item = items[index]
            await self.ctx.emit(
                EventKind.WAYPOINT_REACHED,
                f"reached item {index + 1} of {len(items)}",
                index=index,
                total=len(items),
                lat_deg=item.point.lat,
                lon_deg=item.point.lon,
                alt_amsl_m=item.point.alt_amsl,
            )
            self.ctx.notes.reached_item = index
        return st.mission_current >= len(items)


class _TakeoffBase(_MissionPhase):
    """Done when airborne at the take-off item's altitude (or past it).

    PX4 disarms a vehicle that has not taken off within COM_DISARM_PRFLT of arming (10 s; a
    slow link's late answers, or the home confirmation, can spend that): a started mission then
    sits disarmed on the ground. The phase arms and starts it again, ``DISARM_RESTARTS`` times.
    """

    def __init__(self, ctx: MissionContext) -> None:
        super().__init__(ctx)
        self._disarmed_since: float | None = None
        self._restarts = 0

    async def _arm_and_start(self) -> Trigger | None:
        vehicle = self.ctx.vehicle
        st = vehicle.state()
        must_arm = not st.armed
        if st.armed and st.landed_known and not st.in_air:
            # Just landed (a delivery right after the last one): PX4 disarms a landed vehicle by
            # itself within seconds (COM_DISARM_LAND) and the mission started now dies with it.
            result = await vehicle.disarm()
            if not result.ok:
                return await self.failed("disarm before a new take-off", result)
            must_arm = True
        if must_arm:
            if vehicle.state().flight_mode not in ARMABLE_MODES:
                # PX4 refuses to arm in the land mode it stays in after a touchdown.
                result = await self.ctx.command_mode(HOLD_MODES, vehicle.hold())
                if not result.ok:
                    return await self.failed("switch to hold before arming", result)
            if (fault := await self._arm()) is not None:
                return fault
        await self._armed()
        if not vehicle.state().armed and (fault := await self._arm()) is not None:
            return fault  # disarmed by the autopilot meanwhile
        self._disarmed_since = None
        return await self._start()

    async def _arm(self) -> Trigger | None:
        vehicle, f = self.ctx.vehicle, self.ctx.settings.flight
        result = await vehicle.arm()
        for _ in range(f.arm_retries):
            if result.ok:
                break
            await asyncio.sleep(f.arm_retry_s)  # health checks settle a moment after a landing
            result = await vehicle.arm()
        return None if result.ok else await self.failed("arm", result)

    async def _armed(self) -> None:
        """Armed at the take-off point, before the mission starts."""

    async def update(self) -> Trigger | None:
        await self._report_progress()
        st = self.ctx.vehicle.state()
        target = self.items()[0].point.alt_amsl
        if (
            st.in_air
            and st.position is not None
            and (
                st.mission_current >= 1
                or st.position.alt_amsl >= target - self.ctx.settings.flight.acceptance_radius_m
            )
        ):
            return Trigger.AIRBORNE
        if (restart := await self._disarmed_on_the_ground(st)) is not None:
            return restart
        return Trigger.FAULT if self.timed_out() else None

    async def _disarmed_on_the_ground(self, st: VehicleState) -> Trigger | None:
        """Arm and start again a mission the autopilot disarmed under before it took off."""
        if st.armed or st.in_air:
            self._disarmed_since = None
            return None
        now = self.ctx.clock()
        if self._disarmed_since is None:
            self._disarmed_since = now  # the state may lag the start by a heartbeat or two
            return None
        if now - self._disarmed_since < DISARMED_GRACE_S:
            return None
        if self._restarts >= DISARM_RESTARTS:
            return await self.failed(
                "take off",
                Result.failure(
                    f"the autopilot disarmed before take-off {self._restarts + 1} times"
                ),
            )
        self._restarts += 1
        await self.ctx.emit(
            EventKind.WARNING,
            "the autopilot disarmed before the take-off: arming and starting again",
        )
        return await self._arm_and_start()


class TakeoffPhase(_TakeoffBase):
    """Arm and start M; its first item takes off at dp_1."""

    state = AgentState.TAKEOFF

    def items(self) -> Sequence[MissionItem]:
        return self.ctx.require_delivery().outbound_items

    async def activate(self, resuming: bool) -> Trigger | None:
        if not resuming:
            self.ctx.notes.reached_item = -1
        return await self._arm_and_start()


class PassedItemWatch:
    """Notices a waypoint the vehicle flew past while the autopilot still has it as current.

    PX4 accepts a multicopter waypoint only inside its acceptance radius *and* its altitude
    radius (NAV_MC_ALT_RAD, 0.8 m): a vehicle that passes it too high or too low never accepts
    it and, seen against PX4 main's SIH after the climb PX4 inserts on a resume, creeps on
    along the leg. Passed: it came within ``near_m`` of the item and is now ``away_m``
    farther than that closest approach (wide enough for the progress report to lag).
    """

    def __init__(self, near_m: float = 5.0, away_m: float = 15.0) -> None:
        self.near_m = near_m
        self.away_m = away_m
        self._index = -1
        self._closest = math.inf

    def passed(self, index: int, distance_m: float) -> bool:
        if index != self._index:
            self._index, self._closest = index, distance_m
            return False
        self._closest = min(self._closest, distance_m)
        return self._closest <= self.near_m and distance_m - self._closest >= self.away_m

    def reset(self) -> None:
        self._index, self._closest = -1, math.inf


class EnroutePhase(_MissionPhase):
    """Fly M to the approach point over dp_n."""

    state = AgentState.ENROUTE
    #: Re-flights in one phase before the operator is left to decide (a hold).
    MAX_REFLIGHTS = 2

    def __init__(self, ctx: MissionContext) -> None:
        super().__init__(ctx)
        self._passed = PassedItemWatch()
        self._reflights = 0

    def items(self) -> Sequence[MissionItem]:
        return self.ctx.require_delivery().outbound_items

    async def activate(self, resuming: bool) -> Trigger | None:
        self.ctx.expected_modes = MISSION_MODES
        return await self._start() if resuming else None

    async def update(self) -> Trigger | None:
        if await self._report_progress():
            return Trigger.ARRIVED
        if (stop := await stop_for_obstacle(self.ctx)) is not None:
            return stop
        st = self.ctx.vehicle.state()
        items = self.items()
        if st.mission_total == len(items) and st.mission_current >= len(items) - 1:
            # On the last leg: PX4 switches to hold (loiter) as the mission ends, maybe before
            # its progress says so; that is the mission's end, not someone else's hold.
            self.ctx.expected_modes = MISSION_MODES | HOLD_MODES
        if self._flew_past(st, items):
            return await self._fly_again(st.mission_current, len(items))
        return Trigger.FAULT if self.timed_out() else None

    def _flew_past(self, st: VehicleState, items: Sequence[MissionItem]) -> bool:
        if (
            st.flight_mode is not FlightMode.MISSION
            or st.position is None
            or st.mission_total != len(items)
            or not 0 <= st.mission_current < len(items)
        ):
            return False
        item = items[st.mission_current]
        if item.command is NavCommand.TAKEOFF:
            return False  # flown straight up from where the vehicle stands
        return self._passed.passed(st.mission_current, distance_m(st.position, item.point))

    async def _fly_again(self, index: int, total: int) -> Trigger | None:
        """Re-enter the mission (a hold, then mission mode): PX4 issues the item afresh and the
        vehicle flies back to it. After ``MAX_REFLIGHTS`` the operator decides."""
        self._passed.reset()
        if self._reflights >= self.MAX_REFLIGHTS:
            await self.ctx.emit(
                EventKind.WARNING,
                f"the autopilot does not accept item {index + 1} of {total}: holding",
                index=index,
                total=total,
            )
            return Trigger.HOLD
        self._reflights += 1
        await self.ctx.emit(
            EventKind.WARNING,
            f"flew past item {index + 1} of {total} without the autopilot accepting it: "
            "flying it again",
            index=index,
            total=total,
        )
        result = await self.ctx.command_mode(MISSION_MODES | HOLD_MODES, self.ctx.vehicle.hold())
        if not result.ok:
            return await self.failed("hold to fly an item again", result)
        return await self._start()


class ReturnTakeoffPhase(_TakeoffBase):
    """Upload R on the roof, arm and start it; its first item takes off at dp_n."""

    state = AgentState.RETURN_TAKEOFF

    def items(self) -> Sequence[MissionItem]:
        return self.ctx.require_delivery().inbound_items

    async def activate(self, resuming: bool) -> Trigger | None:
        if not resuming:
            self.ctx.notes.reached_item = -1
            result = await self.ctx.vehicle.upload_mission(self.items())
            if not result.ok:
                return await self.failed("upload return mission", result)
            await self.ctx.emit(
                EventKind.MISSION_UPLOADED,
                "return mission uploaded",
                mission="R",
                items=len(self.items()),
            )
        return await self._arm_and_start()

    async def _armed(self) -> None:
        """PX4 made the roof its home when it armed (and when it stood there disarmed): set home
        back to dp_1, so that a return to launch on the way back, the operator's or a failsafe's,
        goes to base and not to the customer's roof. PX4 keeps a home set by command through later
        arming, so the next delivery from dp_1 starts with home at dp_1 as well."""
        home = self.ctx.require_delivery().home
        result = await self.ctx.vehicle.set_home(home)
        for _ in range(self.ctx.settings.flight.arm_retries):
            if result.ok:
                break
            await asyncio.sleep(self.ctx.settings.flight.arm_retry_s)
            result = await self.ctx.vehicle.set_home(home)
        if result.ok:
            log.info("home set back to dp_1", lat=home.lat, lon=home.lon, alt_amsl=home.alt_amsl)
        else:
            await self.ctx.emit(
                EventKind.WARNING,
                "home could not be set back to dp_1: a return to launch would go to the "
                f"destination ({result.message})",
            )


class ReturningPhase(EnroutePhase):
    """Fly R to the approach point over dp_1."""

    state = AgentState.RETURNING

    def items(self) -> Sequence[MissionItem]:
        return self.ctx.require_delivery().inbound_items
