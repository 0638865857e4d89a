"""L(dp): approach, vision (precision) landing, position landing, landing at home.

``APPROACH`` starts a vision landing attempt over dp_n (``ctx.vision``): from
the first control step the vehicle is in offboard, the ``PrecisionLander``
holding it over dp_n (or flying its search pattern) while the camera looks;
the first accepted detection hands the same attempt to ``PRECISION_LANDING``,
down to touchdown; the lander giving up (not found, lost for good) means a
``POSITION_LANDING`` on its last estimate, else on dp_n. No camera, or vision
off for the delivery: a position landing at once. ``HOME_LANDING`` is L(dp_1):
the same vision landing over the home pad when it has a marker, else a
position landing on dp_1. Every decision is an event; at dp_n the descent
reports ``landing_estimate`` events and touchdown a ``landing_result``.
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar

import structlog

from drone_agent.vision.config import NotFoundPolicy
from drone_agent.vision.landing import LandingStep
from drone_agent.vision.landing_stages import LanderStage
from skydrop_contracts.enums import AgentState, EventKind
from skydrop_contracts.geo import GeoPoint, distance_m

from ...vehicle.base import FlightMode, Result
from ..context import MissionContext
from ..machine import Trigger
from .base import Phase, TouchdownWatch

HOLD_MODES = frozenset({FlightMode.HOLD})
LAND_MODES = frozenset({FlightMode.LAND})
OFFBOARD_MODES = frozenset({FlightMode.OFFBOARD})
log = structlog.get_logger(__name__)
#: A position landing that cannot settle over the point in this time lands where it is.
SETTLE_TIMEOUT_S = 20.0


async def emit_landed(
    phase: Phase, target: GeoPoint | None, where: GeoPoint | None, error: float | None = None
) -> None:
    """``where``: the touchdown position (``TouchdownWatch.position``), else the latest.

    ``error``: the miss as the vision landing measured it (the marker's offset from the
    vehicle); without it, the distance from ``where`` to ``target``.
    """
    st = phase.ctx.vehicle.state()
    where = where or st.position
    if error is None:
        error = distance_m(where, target) if where and target else None
    if error is not None:
        phase.ctx.notes.touchdown_error_m = float(error)
    await phase.ctx.emit(
        EventKind.LANDED,
        "landed" if error is None else f"landed {error:.2f} m from the target",
        lat_deg=where.lat if where else None,
        lon_deg=where.lon if where else None,
        alt_amsl_m=where.alt_amsl if where else None,
        target_error_m=error,
        range_m=st.range_m,
    )


class _VisionPhase(Phase):
    """A phase that runs (part of) a vision landing attempt."""

    point: ClassVar[str] = "destination"

    def __init__(self, ctx: MissionContext) -> None:
        super().__init__(ctx)
        self._camera_warned = False

    def rate_hz(self) -> float:
        if self.ctx.landing_run is None:
            return super().rate_hz()
        return self.ctx.settings.landing.setpoint_rate_hz  # each step is a new setpoint

    async def _begin_vision(self, reference: GeoPoint) -> Result:
        vision = self.ctx.vision
        assert vision is not None
        policy = (
            NotFoundPolicy(self.ctx.require_delivery().assignment.landing.on_marker_not_found)
            if self.point == "destination"
            else NotFoundPolicy.POSITION_LAND
        )
        run = vision.begin(reference, self.ctx.vehicle.state, self.ctx.clock, policy)
        await run.start()
        self.ctx.landing_run = run
        result = await self.ctx.command_mode(OFFBOARD_MODES, self.ctx.vehicle.start_offboard())
        if not result.ok:
            await self._end_vision()
            await self.ctx.emit(
                EventKind.LANDING_DECISION,
                f"offboard refused ({result.message}): position landing",
                decision="position_land",
                reason="offboard_refused",
                point=self.point,
            )
            return result
        await self.ctx.emit(
            EventKind.LANDING_DECISION,
            f"vision landing: looking for the marker over the {self.point} "
            f"(detector {vision.camera.detector.name})",
            decision="acquire",
            point=self.point,
            detector=vision.camera.detector.name,
        )
        return result

    async def _end_vision(self) -> None:
        run, self.ctx.landing_run = self.ctx.landing_run, None
        if run is not None:
            await run.stop()
        if self.ctx.vehicle.state().flight_mode is FlightMode.OFFBOARD:
            await self.ctx.vehicle.stop_offboard()  # never when someone else took the vehicle

    async def _vision_update(self) -> LandingStep | None:
        """One step of the attempt: feed the lander, emit its events, stream its setpoint."""
        run = self.ctx.landing_run
        sample = run.sample() if run is not None else None
        if run is None or sample is None:
            return None
        step = run.step(sample)
        log.debug(
            "landing step",
            point=self.point,
            t_s=round(sample.t_s, 3),
            stage=step.stage.value,
            detected=step.detected,
            height_m=step.height_m,
            estimate_ne_m=None
            if step.estimate_ned_m is None
            else step.estimate_ned_m[:2].round(2).tolist(),
            vehicle_ne_m=sample.position_ned_m[:2].round(2).tolist(),
            setpoint_ned_m_s=step.velocity_ned_m_s.round(2).tolist(),
        )
        for kind, message, body in step.events:
            if kind is not EventKind.LANDING_ESTIMATE:  # reported by height, below
                await self.ctx.emit(kind, message, point=self.point, **body)
        report = run.estimate_report(step) if self.point == "destination" else None
        if report is not None:
            await self.ctx.emit(
                EventKind.LANDING_ESTIMATE,
                f"marker estimate at {report['height_m']:.1f} m",
                point=self.point,
                **report,
            )
        if run.camera_error and not self._camera_warned:
            self._camera_warned = True
            await self.ctx.emit(EventKind.WARNING, f"camera failed: {run.camera_error}")
        if step.target_geo is not None:  # L where the autopilot's frame puts it now
            self.ctx.landing_target = run.touchdown_target or step.target_geo
        if step.give_up:
            return step
        vn, ve, vd = (float(v) for v in step.velocity_ned_m_s)
        result = await self.ctx.vehicle.set_velocity_ned(vn, ve, vd, step.yaw_rad)
        if not result.ok:
            await self.ctx.emit(
                EventKind.LANDING_DECISION,
                f"setpoint refused ({result.message}): position landing",
                decision="position_land",
                reason="setpoint_refused",
                point=self.point,
            )
            return dataclasses.replace(step, give_up=True)
        return step


class ApproachPhase(_VisionPhase):
    """Over dp_n at the approach height: look for the marker (offboard, the lander holding or searching)."""

    state = AgentState.APPROACH

    async def activate(self, resuming: bool) -> Trigger | None:
        self._handover = False
        delivery = self.ctx.require_delivery()
        self.ctx.landing_target = delivery.destination
        if self.ctx.vision is None or not delivery.assignment.landing.use_vision:
            reason = "vision disabled for this delivery" if self.ctx.vision else "no camera"
            await self.ctx.emit(
                EventKind.LANDING_DECISION,
                f"position landing: {reason}",
                decision="position_land",
                reason=reason,
                point=self.point,
            )
            return Trigger.MARKER_NOT_FOUND
        result = await self._begin_vision(delivery.destination)
        return None if result.ok else Trigger.MARKER_NOT_FOUND

    async def update(self) -> Trigger | None:
        step = await self._vision_update()
        if step is not None and step.give_up:
            return Trigger.MARKER_NOT_FOUND
        if step is not None and step.stage in (LanderStage.DESCENDING, LanderStage.TOUCHDOWN):
            self._handover = True  # the precision landing goes on with this attempt
            return Trigger.MARKER_FOUND
        return Trigger.FAULT if self.timed_out() else None

    async def deactivate(self) -> None:
        if not self._handover:
            await self._end_vision()


class PrecisionLandingPhase(_VisionPhase):
    """The vision landing on the marker, down to touchdown."""

    state = AgentState.PRECISION_LANDING

    async def activate(self, resuming: bool) -> Trigger | None:
        self._touchdown = TouchdownWatch()
        if self.ctx.landing_run is None:  # resumed after a hold: a fresh attempt
            if self.ctx.vision is None:
                return Trigger.FALLBACK
            result = await self._begin_vision(self.ctx.require_delivery().destination)
            if not result.ok:
                return Trigger.FALLBACK
        return None

    async def update(self) -> Trigger | None:
        st = self.ctx.vehicle.state()
        if self._touchdown.landed(st, self.ctx.clock()):
            target = self.ctx.landing_target or self.ctx.require_delivery().destination
            run = self.ctx.landing_run
            where = (run and run.touchdown_position) or self._touchdown.position or st.position
            error = None
            if run is not None:
                figures = run.result(where, self.ctx.landing_target)
                error = figures.get("target_error_m")
                await self.ctx.emit(
                    EventKind.LANDING_RESULT,
                    "vision landing"
                    + ("" if error is None else f" {error:.2f} m from the marker estimate"),
                    point=self.point,
                    **figures,
                )
            await emit_landed(self, target, where, error)
            return Trigger.TOUCHDOWN
        step = await self._vision_update()
        if step is not None and step.give_up:
            return Trigger.FALLBACK
        return Trigger.FAULT if self.timed_out() else None

    async def deactivate(self) -> None:
        await self._end_vision()


class PositionLandingPhase(Phase):
    """Fly over the point (the vision estimate if there is one, else dp_n), settle, let the autopilot land."""

    state = AgentState.POSITION_LANDING

    def target(self) -> GeoPoint:
        point = self.ctx.require_delivery().destination
        estimate = self.ctx.landing_target
        # An estimate far from dp_n is a lost track, not the pad: landing there put the vehicle
        # on the ground beside the building.
        radius = self.ctx.settings.flight.position_land_estimate_radius_m
        if estimate is None or distance_m(estimate, point) > radius:
            return point
        return estimate

    async def activate(self, resuming: bool) -> Trigger | None:
        self._touchdown = TouchdownWatch()
        self._descending = False
        self._settle_from = self.ctx.clock()
        st = self.ctx.vehicle.state()
        target = self.target()
        alt = max(st.position.alt_amsl if st.position else target.alt_amsl, target.alt_amsl + 2.0)
        result = await self.ctx.command_mode(
            HOLD_MODES,
            self.ctx.vehicle.goto(GeoPoint(lat=target.lat, lon=target.lon, alt_amsl=alt)),
        )
        if not result.ok:
            return await self.failed("go to the landing point", result)
        return None

    async def touched_down(self) -> None:
        where = self._touchdown.position or self.ctx.vehicle.state().position
        target = self.target()
        error = distance_m(where, target) if where else None
        on_estimate = target != self.ctx.require_delivery().destination
        await self.ctx.emit(
            EventKind.LANDING_RESULT,
            "position landing" + ("" if error is None else f" {error:.2f} m from the target"),
            point="destination",
            method="position",
            target_error_m=None if error is None else round(error, 3),
            target="marker_estimate" if on_estimate else "dp_n",
        )
        await emit_landed(self, target, where)

    async def update(self) -> Trigger | None:
        st = self.ctx.vehicle.state()
        now = self.ctx.clock()
        if self._descending:
            if self._touchdown.landed(st, now):
                await self.touched_down()
                return Trigger.TOUCHDOWN
            return Trigger.FAULT if self.timed_out() else None
        if st.position is None:
            return None
        error = distance_m(st.position, self.target())
        speed = st.ground_speed_m_s() or 0.0
        f = self.ctx.settings.flight
        settled = error <= f.position_land_radius_m and speed <= f.settle_speed_m_s
        if settled or now - self._settle_from > SETTLE_TIMEOUT_S:
            if not settled:
                await self.ctx.emit(
                    EventKind.WARNING,
                    f"could not settle over the point ({error:.2f} m): landing here",
                )
            result = await self.ctx.command_mode(LAND_MODES, self.ctx.vehicle.land())
            if not result.ok:
                return await self.failed("land", result)
            self._descending = True
        return None


class HomeLandingPhase(_VisionPhase, PositionLandingPhase):
    """L(dp_1): a vision landing on the home pad's marker when there is one, else by position."""

    state = AgentState.HOME_LANDING
    point = "home"

    def target(self) -> GeoPoint:
        return self.ctx.landing_target or self.ctx.require_delivery().home

    async def activate(self, resuming: bool) -> Trigger | None:
        self._vision = False
        self.ctx.landing_target = None  # the destination's estimate is not the home pad's
        delivery = self.ctx.require_delivery()
        vision = self.ctx.vision
        if vision is not None and vision.home_landing and delivery.assignment.landing.use_vision:
            self._touchdown = TouchdownWatch()
            self._vision = (await self._begin_vision(delivery.home)).ok
            if self._vision:
                return None
        return await PositionLandingPhase.activate(self, resuming)

    async def touched_down(self) -> None:
        run = self.ctx.landing_run if self._vision else None
        offset = run.touchdown_offset_m if run is not None else None
        where = (run and run.touchdown_position) or self._touchdown.position
        await emit_landed(self, self.target(), where, offset)

    async def update(self) -> Trigger | None:
        if not self._vision:
            return await PositionLandingPhase.update(self)
        st = self.ctx.vehicle.state()
        if self._touchdown.landed(st, self.ctx.clock()):
            await self.touched_down()
            return Trigger.TOUCHDOWN
        step = await self._vision_update()
        if step is not None and step.give_up:
            self._vision = False
            await self._end_vision()
            return await PositionLandingPhase.activate(self, False)
        return Trigger.FAULT if self.timed_out() else None

    async def deactivate(self) -> None:
        await self._end_vision()
