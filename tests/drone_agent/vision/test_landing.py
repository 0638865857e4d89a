"""The precision lander's closed loop and decisions, with a kinematic vehicle and a perfect detector.

The detector here is the renderer's projection of the true marker (what a
perfect detector would return), so these tests exercise Algorithm 1, the
profiles and the policies, not the network.

"The paper" is the reference paper cited in docs/architecture.md.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from drone_agent.sim.camera import CameraRenderer
from drone_agent.sim.world import World
from drone_agent.vision.config import (
    DescentProfile,
    EstimateFilter,
    EstimateFrame,
    LandingConfig,
    NotFoundPolicy,
)
from drone_agent.vision.detectors.base import Detection
from drone_agent.vision.fisheye import CameraCalibration, rotation_from_rpy
from drone_agent.vision.landing import LandingStep, PrecisionLander, VehicleSample
from drone_agent.vision.landing_stages import LanderStage
from skydrop_contracts.enums import EventKind
from skydrop_contracts.geo import LocalProjection
from tests.support.narrow import known

from .conftest import marker_down, range_reading

DT = 0.05
GEAR_M = 0.30  # centre of mass above the pad when landed (the simulator's default)


class Kinematic:
    """A vehicle whose velocity follows the setpoint with a lag; level flight, fixed heading.

    ``wind`` is a drift its velocity loop does not cancel (no integrator): it lands in ``vel``.
    """

    def __init__(self, pos: np.ndarray, yaw: float = 0.4) -> None:
        self.pos = pos.astype(float)
        self.vel = np.zeros(3)
        self.wind = np.zeros(3)
        self.R = rotation_from_rpy(0.0, 0.0, yaw)
        self.t = 0.0

    def step(self, cmd: np.ndarray) -> None:
        self.vel += (cmd + self.wind - self.vel) * min(1.0, DT / 0.3)
        self.pos += self.vel * DT
        self.t += DT


class Scenario:
    def __init__(
        self,
        renderer: CameraRenderer,
        world: World,
        config: LandingConfig,
        start_off: tuple[float, float, float],
    ) -> None:
        self.renderer, self.world = renderer, world
        m = world.marker("destination")
        self.truth = np.array([m.north_m, m.east_m, marker_down(world)])
        self.vehicle = Kinematic(self.truth + np.array(start_off))
        guess = self.truth + np.array([1.0, -0.5, 0.0])  # dp_n is not exactly the marker
        self.lander = PrecisionLander(config, renderer.calibration, guess, reference=world.origin)
        self.steps: list[LandingStep] = []
        self.track: list[np.ndarray] = []  # the vehicle's true position, every vehicle step
        self.blind = False  # the camera sees nothing
        self.gps_wander_m_s = np.zeros(3)  # the autopilot's position error grows at this rate
        # Below this height the detector's second stage stops confirming the pad: its box comes
        # as a candidate, its centre this far off (a regression, not the H's outline).
        self.unconfirmed_below_m: float | None = None
        self.candidate_shift_px = 25.0

    def stage(self) -> LanderStage:
        """The lander's stage after the latest step."""
        return self.steps[-1].stage

    def nav_error(self) -> np.ndarray:
        return self.gps_wander_m_s * self.vehicle.t

    def sample(self) -> VehicleSample:
        v = self.vehicle
        return VehicleSample(
            v.t,
            v.pos + self.nav_error(),
            v.vel.copy(),
            v.R,
            range_reading(v.pos, v.R, self.truth[2]),
        )

    def detections(self) -> list[Detection]:
        v = self.vehicle
        proj = self.renderer.project_marker("destination", v.pos, v.R)
        if self.blind or not proj.visible or proj.bbox_px is None:
            return []
        c = known(proj.center_px)
        return [Detection(box_px=proj.bbox_px, center_px=(float(c[0]), float(c[1])), score=0.9)]

    def sighting(self) -> tuple[list[Detection], list[Detection]]:
        """The detections and candidates of the frame now."""
        found = self.detections()
        height = self.truth[2] - self.vehicle.pos[2]
        if self.unconfirmed_below_m is None or height >= self.unconfirmed_below_m:
            return found, []
        shift = self.candidate_shift_px
        return [], [replace(d, center_px=(d.center_px[0] + shift, d.center_px[1])) for d in found]

    def run(self, seconds: float, until_done: bool = True, every: int = 1) -> LandingStep:
        """``every``: the lander steps once every that many vehicle steps; its command holds."""
        step = None
        for i in range(int(seconds / DT)):
            if step is None or i % every == 0:
                detections, candidates = self.sighting()
                step = self.lander.update(self.sample(), detections, candidates=candidates)
                self.steps.append(step)
                if until_done and step.done:
                    break
            v = self.vehicle
            before = v.pos.copy()
            v.step(step.velocity_ned_m_s)
            self.track.append(v.pos.copy())
            if v.pos[2] >= self.truth[2] - GEAR_M:  # the pad stops it, and it does not slide
                v.pos[:] = (before[0], before[1], self.truth[2] - GEAR_M)
                v.vel[:] = 0.0
        assert step is not None
        return step

    def events(self, kind: EventKind) -> list[tuple[EventKind, str, dict]]:
        return [e for s in self.steps for e in s.events if e[0] is kind]


@pytest.mark.parametrize("profile", [DescentProfile.PAPER, DescentProfile.GATED])
@pytest.mark.parametrize("start", [(0.0, 0.0, -10.0), (5.0, -6.0, -10.0)])
def test_lands_on_the_marker(
    renderer: CameraRenderer,
    world: World,
    profile: DescentProfile,
    start: tuple[float, float, float],
) -> None:
    sc = Scenario(renderer, world, LandingConfig(profile=profile), start)
    last = sc.run(180.0)
    assert last.touchdown and not last.give_up
    assert np.hypot(*(sc.vehicle.pos[:2] - sc.truth[:2])) < 0.05
    assert len(sc.events(EventKind.MARKER_DETECTED)) == 1
    assert sc.events(EventKind.LANDING_ESTIMATE)
    geo = last.estimate_geo
    assert geo is not None and abs(geo.alt_amsl - world.marker("destination").alt_amsl) < 0.05


@pytest.mark.parametrize(
    ("limit", "damped"), [(LandingConfig().loop_gain_limit, True), (50.0, False)]
)
def test_a_slow_control_loop_gets_lower_gains_and_stays_damped(
    renderer: CameraRenderer, world: World, limit: float, damped: bool
) -> None:
    """Each command held 1 s of the vehicle's time (a loaded machine, an autopilot faster
    than real time): at the full Kp the vehicle swings across the pad; with Kp capped to
    ``loop_gain_limit`` / period it closes in on it."""
    sc = Scenario(renderer, world, LandingConfig(loop_gain_limit=limit), (3.0, 0.0, -8.0))
    sc.run(30.0, until_done=False, every=20)
    late = [float(np.hypot(*(p[:2] - sc.truth[:2]))) for p in sc.track[-int(10.0 / DT) :]]
    assert (max(late) < 0.3) is damped, max(late)


def test_paper_profile_descends_slowly_while_far(renderer: CameraRenderer, world: World) -> None:
    sc = Scenario(renderer, world, LandingConfig(kp=(0.05, 0.05)), (7.0, 0.0, -10.0))
    sc.run(2.0, until_done=False)
    assert sc.steps[-1].velocity_ned_m_s[2] == pytest.approx(0.1)
    gated = Scenario(
        renderer,
        world,
        LandingConfig(kp=(0.05, 0.05), profile=DescentProfile.GATED),
        (7.0, 0.0, -10.0),
    )
    gated.run(2.0, until_done=False)
    assert gated.steps[-1].velocity_ned_m_s[2] == 0.0


def test_keeps_the_last_estimate_when_the_marker_is_not_seen(
    renderer: CameraRenderer, world: World
) -> None:
    sc = Scenario(renderer, world, LandingConfig(filter=EstimateFilter.NONE), (1.0, 1.0, -8.0))
    sc.run(1.0, until_done=False)
    before = known(sc.steps[-1].estimate_ned_m).copy()
    sc.blind = True
    sc.run(0.4, until_done=False)
    assert not sc.steps[-1].detected and sc.steps[-1].fix_ned_m is None
    assert np.array_equal(known(sc.steps[-1].estimate_ned_m), before)
    # The marker in the landing's frame (its odometry: the vehicle moved by its velocity).
    truth = sc.lander.frame.to_landing(sc.vehicle.t, sc.truth)
    assert np.linalg.norm(before[:2] - truth[:2]) < 0.02


def test_lost_marker_holds_then_climbs_then_gives_up(
    renderer: CameraRenderer, world: World
) -> None:
    cfg = LandingConfig(
        lost_hold_after_s=0.5, lost_climb_after_s=2.0, max_climb_m=1.0, lost_give_up_s=6.0
    )
    sc = Scenario(renderer, world, cfg, (0.0, 0.0, -6.0))
    sc.run(2.0, until_done=False)
    sc.blind = True
    sc.run(1.0, until_done=False)
    assert sc.stage() is LanderStage.HOLDING
    assert sc.steps[-1].velocity_ned_m_s[2] == 0.0
    assert len(sc.events(EventKind.MARKER_LOST)) == 1
    down_at_hold = sc.vehicle.pos[2]
    sc.run(2.0, until_done=False)
    assert sc.stage() is LanderStage.REACQUIRING
    assert sc.vehicle.pos[2] < down_at_hold - 0.3  # climbing (down decreases)
    sc.run(2.0, until_done=False)
    assert sc.vehicle.pos[2] > down_at_hold - 1.3  # no higher than max_climb_m
    last = sc.run(3.0)
    assert last.give_up and last.stage is LanderStage.POSITION_LANDING
    decisions = [e[2]["decision"] for e in sc.events(EventKind.LANDING_DECISION)]
    assert decisions == ["hold", "climb", "position_land"]


def _flicker(sc: Scenario, seconds: float, every_s: float) -> float:
    """The marker seen in one frame every ``every_s``; returns the highest point (least down)."""
    top = sc.vehicle.pos[2]
    for i in range(int(seconds / DT)):
        sc.blind = i % int(every_s / DT) != 0
        step = sc.run(DT, until_done=False)
        assert not step.done
        top = min(top, sc.vehicle.pos[2])
    return top


def test_a_marker_seen_now_and_then_does_not_ratchet_the_vehicle_up(
    renderer: CameraRenderer, world: World
) -> None:
    # Each sighting ends a loss; the next loss must not climb max_climb_m above where that
    # sighting happened (up in the climb), or a pad seen in one frame of 60 lifts the vehicle away.
    cfg = LandingConfig(lost_climb_after_s=1.0, max_climb_m=2.0, lost_give_up_s=30.0)
    sc = Scenario(renderer, world, cfg, (0.0, 0.0, -10.0))
    while known(sc.run(DT, until_done=False).height_m) > 4.0:
        pass
    lost_down = sc.vehicle.pos[2]
    top = _flicker(sc, 25.0, every_s=3.0)
    assert lost_down - 2.1 < top < lost_down - 1.5  # climbed, but from the lowest loss only
    # And never above where the landing began: higher up the pad only gets smaller.
    high = Scenario(renderer, world, cfg.model_copy(update={"max_climb_m": 5.0}), (0, 0, -10.0))
    start_down = high.vehicle.pos[2]
    high.run(0.5, until_done=False)
    assert _flicker(high, 25.0, every_s=3.0) > start_down - 0.2  # the lag's overshoot


def test_no_touchdown_within_the_landing_timeout_lands_by_position(
    renderer: CameraRenderer, world: World
) -> None:
    cfg = LandingConfig(acquire_timeout_s=60.0, landing_timeout_s=8.0)
    sc = Scenario(renderer, world, cfg, (0.0, 0.0, -10.0))
    sc.blind = True
    last = sc.run(30.0)
    assert last.give_up and last.stage is LanderStage.POSITION_LANDING
    assert sc.vehicle.t == pytest.approx(8.0, abs=0.1)
    (decision,) = sc.events(EventKind.LANDING_DECISION)
    assert decision[2]["decision"] == "position_land"
    assert decision[2]["reason"] == "landing_timeout"


def test_reacquiring_resumes_the_descent(renderer: CameraRenderer, world: World) -> None:
    sc = Scenario(renderer, world, LandingConfig(), (0.0, 0.0, -6.0))
    sc.run(2.0, until_done=False)
    sc.blind = True
    sc.run(1.5, until_done=False)
    sc.blind = False
    sc.run(0.2, until_done=False)
    assert sc.steps[-1].stage is LanderStage.DESCENDING
    assert len(sc.events(EventKind.MARKER_REACQUIRED)) == 1
    assert sc.steps[-1].velocity_ned_m_s[2] > 0


def test_below_the_blind_height_the_descent_goes_on(renderer: CameraRenderer, world: World) -> None:
    sc = Scenario(renderer, world, LandingConfig(), (0.0, 0.0, -2.0))
    sc.run(3.0, until_done=False)  # down to ~1 m lens height
    while known(sc.steps[-1].height_m) > 0.8:
        sc.run(DT, until_done=False)
    sc.blind = True
    last = sc.run(10.0)
    assert last.touchdown
    assert not sc.events(EventKind.MARKER_LOST)


def test_below_the_blind_height_fixes_do_not_move_the_estimate(
    renderer: CameraRenderer, world: World
) -> None:
    """A partial pad's centroid is biased near the ground: the estimate from above is kept."""
    sc = Scenario(renderer, world, LandingConfig(), (0.0, 0.0, -2.0))
    sc.run(3.0, until_done=False)
    while known(sc.steps[-1].height_m) > 0.9:
        sc.run(DT, until_done=False)
    held = known(sc.steps[-1].estimate_ned_m).copy()
    true_detections = sc.detections

    def off_centre() -> list[Detection]:  # the detections now point ~0.5 m off
        return [
            Detection(d.box_px, (d.center_px[0] + 150.0, d.center_px[1]), d.score)
            for d in true_detections()
        ]

    sc.detections = off_centre  # type: ignore[method-assign]
    last = sc.run(10.0)
    assert last.touchdown
    assert np.hypot(*(known(last.estimate_ned_m)[:2] - held[:2])) < 0.05
    assert not any(s.detected for s in sc.steps if known(s.height_m) < 1.0)


def test_not_found_position_landing(renderer: CameraRenderer, world: World) -> None:
    sc = Scenario(renderer, world, LandingConfig(acquire_timeout_s=3.0), (0.0, 0.0, -10.0))
    sc.blind = True
    last = sc.run(10.0)
    assert last.give_up and sc.vehicle.t == pytest.approx(3.0, abs=0.1)
    (event,) = sc.events(EventKind.LANDING_DECISION)
    assert event[2]["decision"] == "position_land" and event[2]["reason"] == "marker_not_found"
    # While acquiring it held height and moved toward dp_n, not the marker.
    assert all(s.velocity_ned_m_s[2] == 0.0 for s in sc.steps[:-1])


def test_not_found_search_pattern_then_position_landing(
    renderer: CameraRenderer, world: World
) -> None:
    cfg = LandingConfig(
        acquire_timeout_s=1.0,
        not_found_policy=NotFoundPolicy.SEARCH,
        search_timeout_s=20.0,
        search_leg_m=2.0,
    )
    sc = Scenario(renderer, world, cfg, (0.0, 0.0, -10.0))
    sc.blind = True
    positions = []
    for _ in range(int(21.5 / DT)):
        step = sc.run(DT, until_done=False)
        positions.append(sc.vehicle.pos[:2].copy())
        if step.give_up:
            break
    assert step.give_up
    decisions = [e[2]["decision"] for e in sc.events(EventKind.LANDING_DECISION)]
    assert decisions == ["search", "position_land"]
    spread = np.ptp(np.array(positions), axis=0)
    assert np.all(spread > 2.5)  # it flew a pattern around the point, not a hover


def test_search_finds_a_marker_off_the_point(renderer: CameraRenderer, world: World) -> None:
    cfg = LandingConfig(
        acquire_timeout_s=1.0, not_found_policy=NotFoundPolicy.SEARCH, search_leg_m=3.0
    )
    sc = Scenario(renderer, world, cfg, (0.0, 0.0, -3.0))
    sc.lander.guess = sc.truth + np.array(
        [6.0, 4.0, 0.0]
    )  # dp_n 7 m off: at 3 m the marker is out of view
    sc.vehicle.pos = sc.lander.guess + np.array([0.0, 0.0, -3.0])
    last = sc.run(120.0)
    assert last.touchdown
    assert (
        np.hypot(*(sc.vehicle.pos[:2] - sc.truth[:2])) < 0.15
    )  # found late and low: less time to converge


def test_a_far_false_detection_does_not_move_the_estimate(
    renderer: CameraRenderer, world: World
) -> None:
    sc = Scenario(renderer, world, LandingConfig(), (0.0, 0.0, -8.0))
    sc.run(1.0, until_done=False)
    before = known(sc.steps[-1].estimate_ned_m).copy()
    true = sc.detections()[0]
    false = Detection(box_px=(10, 10, 40, 40), center_px=(25.0, 25.0), score=0.99)
    step = sc.lander.update(sc.sample(), [false])
    assert not step.detected
    assert np.allclose(known(step.estimate_ned_m), before)
    step = sc.lander.update(sc.sample(), [false, true])  # both seen: the one near the estimate wins
    assert step.detected and np.linalg.norm(known(step.fix_ned_m)[:2] - sc.truth[:2]) < 0.05


def test_a_frame_from_an_older_pose_is_geolocated_from_that_pose(
    renderer: CameraRenderer, world: World
) -> None:
    """A detector that lags: the fix comes from the pose the frame was taken in, the step from now."""
    # The navigation frame: the vehicle is moved here by hand, not by its velocity.
    config = LandingConfig(filter=EstimateFilter.NONE, frame=EstimateFrame.NAVIGATION)
    sc = Scenario(renderer, world, config, (3.0, -2.0, -8.0))
    sc.run(1.0, until_done=False)
    taken, detections = sc.sample(), sc.detections()
    sc.vehicle.pos += np.array([0.5, 0.3, 0.0])  # 0.2 s later at 2.9 m/s
    sc.vehicle.t += 0.2
    now = sc.sample()
    step = sc.lander.update(now, detections, seen=taken)
    assert step.detected and np.linalg.norm(known(step.fix_ned_m)[:2] - sc.truth[:2]) < 0.05
    # ... and the step steers from where the vehicle is now.
    assert step.offset_m == pytest.approx(
        np.hypot(*(sc.truth[:2] - now.position_ned_m[:2])), abs=0.05
    )
    # The same detections taken as if seen now put the marker where the vehicle's move put it.
    stale = sc.lander.update(now, detections)
    assert np.linalg.norm(known(stale.fix_ned_m)[:2] - sc.truth[:2] - [0.5, 0.3]) < 0.05


def test_a_sample_between_two_is_interpolated_in_position_attitude_and_range() -> None:
    a = VehicleSample.from_euler(10.0, (0.0, 0.0, -10.0), (1.0, 0.0, 0.0), 0.0, 0.1, 0.2, 9.8)
    b = VehicleSample.from_euler(10.1, (0.2, 0.4, -10.6), (3.0, 2.0, 0.0), 0.2, 0.1, -0.4, 10.4)
    mid = a.towards(b, 0.25)
    assert mid.t_s == pytest.approx(10.025)
    assert mid.position_ned_m == pytest.approx([0.05, 0.1, -10.15])
    assert mid.velocity_ned_m_s == pytest.approx([1.5, 0.5, 0.0])
    assert mid.range_m == pytest.approx(9.95)
    # A quarter of the turn from a to b, about the turn's own axis (a slerp).
    one = a.R_ned_body.T @ b.R_ned_body
    quarter = a.R_ned_body.T @ mid.R_ned_body
    angle = math.acos((np.trace(one) - 1) / 2)
    assert math.acos((np.trace(quarter) - 1) / 2) == pytest.approx(angle / 4)
    assert np.allclose(quarter @ quarter @ quarter @ quarter, one, atol=1e-9)
    assert a.towards(b, 0.0).R_ned_body == pytest.approx(a.R_ned_body)
    assert a.towards(b, 1.0).R_ned_body == pytest.approx(b.R_ned_body)
    no_range = VehicleSample(b.t_s, b.position_ned_m, b.velocity_ned_m_s, b.R_ned_body, None)
    assert a.towards(no_range, 0.3).range_m == 9.8  # the nearer reading when one is missing
    assert a.towards(no_range, 0.7).range_m is None


def test_vehicle_sample_from_telemetry(world: World) -> None:
    dest = world.marker_geo("destination")
    s = VehicleSample.from_geo(
        1.0, world.origin, dest, (1.0, 0.0, 0.0), (0.0, 0.0, math.pi / 2), 3.0
    )
    m = world.marker("destination")
    assert s.position_ned_m[:2] == pytest.approx([-m.north_m, -m.east_m], abs=0.01)
    assert s.yaw_rad == pytest.approx(math.pi / 2)
    assert s.range_m == 3.0
    assert isinstance(CameraCalibration.load(), CameraCalibration)


def test_a_range_reading_off_the_roof_is_not_the_height(
    renderer: CameraRenderer, world: World
) -> None:
    """Beside the roof the beam meets the ground a storey below: the fix uses the altitude."""
    sc = Scenario(renderer, world, LandingConfig(), (5.0, -6.0, -10.0))
    storey_m = 12.0
    v = sc.vehicle
    sample = VehicleSample(
        v.t, v.pos.copy(), v.vel.copy(), v.R, range_reading(v.pos, v.R, sc.truth[2] + storey_m)
    )
    step = sc.lander.update(sample, sc.detections())
    assert step.detected and step.fix_ned_m is not None
    # The altitude above dp_n (0.0 m here) gives the height; the 22 m range would put it ~6 m off.
    assert np.linalg.norm(step.fix_ned_m[:2] - sc.truth[:2]) < 0.3
    assert step.height_m == pytest.approx(10.0 - 0.2, abs=0.5)


def _down_to(sc: Scenario, height_m: float) -> None:
    sc.run(3.0, until_done=False)
    while known(sc.steps[-1].height_m) > height_m:
        sc.run(DT, until_done=False)


def test_a_gust_in_the_last_stage_holds_the_height_until_back_over_the_pad(
    renderer: CameraRenderer, world: World
) -> None:
    sc = Scenario(renderer, world, LandingConfig(), (0.0, 0.0, -2.0))
    _down_to(sc, 0.28)  # the paper's last stage (0.3 m) used to descend whatever the error
    sc.vehicle.vel[:2] = (2.0, 0.0)  # a gust carries it off
    step = sc.run(DT, until_done=False)
    assert step.velocity_ned_m_s[2] == 0.0
    sc.run(0.5, until_done=False)
    assert np.hypot(*(sc.vehicle.pos[:2] - sc.truth[:2])) > 0.2  # off the pad, still in the air
    assert not sc.steps[-1].touchdown
    last = sc.run(30.0)
    assert last.touchdown
    assert np.hypot(*(sc.vehicle.pos[:2] - sc.truth[:2])) < LandingConfig().final_gate_m
    assert [e[2]["decision"] for e in sc.events(EventKind.LANDING_DECISION)] == ["touchdown"]


class DippingRange(Scenario):
    """A range finder whose every ``dip_every``-th reading is 5 cm short (its noise is 2 cm)."""

    dip_every = 0

    def sample(self) -> VehicleSample:
        s = super().sample()
        if self.dip_every and len(self.steps) % self.dip_every == 0 and s.range_m is not None:
            return replace(s, range_m=s.range_m - 0.05)
        return s


def test_a_dip_of_the_range_under_a_held_height_is_not_a_touchdown(
    renderer: CameraRenderer, world: World
) -> None:
    """The gate holds the vehicle just above the pad's touchdown range, off the pad."""
    config = LandingConfig(gate_timeout_s=60.0)
    sc = DippingRange(renderer, world, config, (0.0, 0.0, -2.0))
    sc.run(3.0, until_done=False)
    while known(sc.sample().range_m) > 0.25:
        sc.run(DT, until_done=False)
    sc.vehicle.vel[:2] = (2.0, 0.0)  # a gust, then a wind that keeps it 0.4 m off
    sc.vehicle.wind[:2] = (0.4 * config.kp[0], 0.0)
    sc.dip_every = 3
    sc.run(4.0, until_done=False)
    held = sc.steps[-40:]
    assert all(s.velocity_ned_m_s[2] == 0.0 for s in held)
    true_range = known(Scenario.sample(sc).range_m)  # held within a few cm of the touchdown range
    assert config.touchdown_range_m < true_range < config.touchdown_range_m + 0.03
    assert not any(s.touchdown for s in sc.steps)
    assert np.hypot(*(sc.vehicle.pos[:2] - sc.truth[:2])) > 0.3
    sc.vehicle.wind[:] = 0.0
    last = sc.run(30.0)
    assert last.touchdown
    assert np.hypot(*(sc.vehicle.pos[:2] - sc.truth[:2])) < config.final_gate_m
    assert _decisions(sc) == ["touchdown"]


def test_over_the_pad_the_touchdown_range_is_a_touchdown_though_the_look_ahead_holds(
    renderer: CameraRenderer, world: World
) -> None:
    """Skimming the pad in a gust (the look-ahead gate closed), it lands rather than skids off."""
    config = LandingConfig()
    sc = Scenario(renderer, world, config, (0.0, 0.0, -2.0))
    sc.run(3.0, until_done=False)
    while known(sc.sample().range_m) > config.touchdown_range_m + 0.02:
        sc.run(DT, until_done=False)
    sc.vehicle.vel[:2] = (0.6, 0.0)  # carried off at 0.6 m/s: 0.3 m ahead, the gate closes
    held = sc.run(DT, until_done=False)
    assert held.velocity_ned_m_s[2] == 0.0 and not held.touchdown
    while known(sc.sample().range_m) > config.touchdown_range_m:  # still sinking: the vertical lag
        held = sc.run(DT, until_done=False)
        assert held.velocity_ned_m_s[2] == 0.0 and not held.touchdown
    off = np.hypot(*(sc.vehicle.pos[:2] - sc.truth[:2]))
    assert off < config.final_gate_m
    step = sc.run(DT, until_done=False)  # the first reading at the touchdown range
    assert step.touchdown and _decisions(sc) == ["touchdown"]


def test_the_gate_looks_ahead_at_the_velocity(renderer: CameraRenderer, world: World) -> None:
    sc = Scenario(renderer, world, LandingConfig(), (0.0, 0.0, -2.0))
    _down_to(sc, 0.7)
    assert sc.steps[-1].velocity_ned_m_s[2] > 0.0  # over the pad: descending
    sc.vehicle.vel[:2] = (0.8, 0.0)  # still over it, but carried off at 0.8 m/s
    step = sc.run(DT, until_done=False)
    assert step.velocity_ned_m_s[2] == 0.0


def test_wind_that_never_lets_it_settle_ends_in_a_landing_after_the_gate_timeout(
    renderer: CameraRenderer, world: World
) -> None:
    sc = Scenario(renderer, world, LandingConfig(gate_timeout_s=3.0), (0.0, 0.0, -3.0))
    kp = LandingConfig().kp[0]
    sc.vehicle.wind[:2] = (0.5 * kp, 0.0)  # it settles wind / kp = 0.5 m off the pad
    last = sc.run(30.0)
    assert last.touchdown
    decisions = [e[2]["decision"] for e in sc.events(EventKind.LANDING_DECISION)]
    assert decisions == ["gate_timeout", "touchdown"]
    held = [s for s in sc.steps if s.velocity_ned_m_s[2] == 0.0 and known(s.height_m) < 1.0]
    assert len(held) * DT == pytest.approx(3.0, abs=0.2)


@pytest.mark.parametrize("filter_kind", [EstimateFilter.RELATIVE, EstimateFilter.NONE])
def test_gps_wander_does_not_move_the_estimate_in_the_odometry_frame(
    renderer: CameraRenderer, world: World, filter_kind: EstimateFilter
) -> None:
    """The autopilot's position drifts 4 cm/s (a standalone receiver's wander, fast): the camera's
    marker stays put in the landing's frame, and a position landing goes where PX4's frame has it."""
    wander = np.array([0.03, -0.025, 0.0])
    odometry = Scenario(renderer, world, LandingConfig(filter=filter_kind), (2.0, 1.0, -10.0))
    odometry.gps_wander_m_s = wander
    last = odometry.run(180.0)
    assert last.touchdown and np.hypot(*(odometry.vehicle.pos[:2] - odometry.truth[:2])) < 0.05
    estimates = np.array(
        [s.estimate_ned_m[:2] for s in odometry.steps if s.estimate_ned_m is not None]
    )
    seconds = len(estimates) * DT
    assert seconds > 15.0 and np.linalg.norm(wander) * seconds > 0.6  # it drifted over half a metre
    # The first estimate is in the autopilot's frame of the first sighting; it is kept there.
    first_sighting = odometry.vehicle.t - seconds
    anchored = odometry.truth[:2] + wander[:2] * first_sighting
    assert np.max(np.hypot(*(estimates - anchored).T)) < 0.08  # the fixes from 10 m: a few cm
    # L carried into the autopilot's frame now: the marker where PX4's drifted frame puts it.
    target = LocalProjection.at(world.origin).to_ned(known(last.target_geo))
    in_autopilot = odometry.truth[:2] + odometry.nav_error()[:2]
    assert np.hypot(target.north_m - in_autopilot[0], target.east_m - in_autopilot[1]) < 0.05
    geo = LocalProjection.at(world.origin).to_ned(known(last.estimate_geo))
    assert np.hypot(geo.north_m - anchored[0], geo.east_m - anchored[1]) < 0.05

    # In the autopilot's frame the same landing's estimate slides with the wander.
    config = LandingConfig(filter=filter_kind, frame=EstimateFrame.NAVIGATION)
    navigation = Scenario(renderer, world, config, (2.0, 1.0, -10.0))
    navigation.gps_wander_m_s = wander
    last = navigation.run(180.0)
    assert last.touchdown and np.hypot(*(navigation.vehicle.pos[:2] - navigation.truth[:2])) < 0.05
    assert np.hypot(*(known(last.estimate_ned_m)[:2] - anchored)) > 0.5


def _decisions(sc: Scenario) -> list[str]:
    return [e[2]["decision"] for e in sc.events(EventKind.LANDING_DECISION)]


def test_a_pad_seen_but_not_confirmed_close_up_is_landed_on_by_the_estimate_from_above(
    renderer: CameraRenderer, world: World
) -> None:
    """A verifier that rejects a bare H below 4 m: its boxes keep the marker tracked, never move L."""
    sc = Scenario(renderer, world, LandingConfig(), (1.5, -1.0, -10.0))
    sc.unconfirmed_below_m = 4.0
    last = sc.run(120.0)
    assert last.touchdown and not last.give_up
    assert np.hypot(*(sc.vehicle.pos[:2] - sc.truth[:2])) < 0.05
    assert not sc.events(EventKind.MARKER_LOST)
    assert _decisions(sc) == ["track_unconfirmed", "touchdown"]
    # L did not move after the last confirmed fix, though the candidates' centres are 25 px off.
    confirmed = [i for i, st in enumerate(sc.steps) if st.detected]
    held = np.array([known(st.estimate_ned_m)[:2] for st in sc.steps[confirmed[-1] :]])
    assert np.max(np.hypot(*(held - held[0]).T)) < 1e-6
    assert all(not st.detected for st in sc.steps[confirmed[-1] + 1 :])


def test_without_candidates_the_same_pad_is_lost_and_climbed_for(
    renderer: CameraRenderer, world: World
) -> None:
    sc = Scenario(renderer, world, LandingConfig(candidate_track_s=0.0), (1.5, -1.0, -10.0))
    sc.unconfirmed_below_m = 4.0
    sc.run(20.0, until_done=False)
    assert sc.events(EventKind.MARKER_LOST)
    assert "climb" in _decisions(sc) and "track_unconfirmed" not in _decisions(sc)


def test_a_candidate_away_from_the_estimate_does_not_keep_the_marker(
    renderer: CameraRenderer, world: World
) -> None:
    sc = Scenario(renderer, world, LandingConfig(), (1.5, -1.0, -10.0))
    sc.unconfirmed_below_m = 4.0
    sc.candidate_shift_px = 400.0  # a look-alike metres from the pad
    sc.run(20.0, until_done=False)
    assert sc.events(EventKind.MARKER_LOST) and "track_unconfirmed" not in _decisions(sc)


def test_candidates_alone_keep_the_marker_only_for_a_while(
    renderer: CameraRenderer, world: World
) -> None:
    config = LandingConfig(candidate_track_s=2.0, profile=DescentProfile.GATED)
    sc = Scenario(renderer, world, config, (1.5, -1.0, -10.0))
    sc.unconfirmed_below_m = 9.0  # confirmed only in the first metre of the descent
    sc.run(30.0, until_done=False)
    decisions = _decisions(sc)
    assert "track_unconfirmed" in decisions and sc.events(EventKind.MARKER_LOST)
    assert decisions.index("track_unconfirmed") < decisions.index("hold")
