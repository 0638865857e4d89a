"""The precision lander's closed loop and decisions, with a kinematic vehicle and a perfect detector.

The detector here is the renderer's projection of the true marker (what a
perfect detector would return), so these tests exercise Algorithm 1, the
profiles and the policies, not the network.

"The paper" is the reference paper cited in docs/architecture.md.
"""

from __future__ import annotations

import numpy as np
import pytest

from drone_agent.sim.camera import CameraRenderer
from drone_agent.sim.world import World
from drone_agent.vision.config import (
    DescentProfile,
    EstimateFilter,
    LandingConfig,
    NotFoundPolicy,
)
from drone_agent.vision.detectors.base import Detection
from drone_agent.vision.landing_stages import LanderStage
from skydrop_contracts.enums import EventKind
from tests.support.narrow import known

from .landing_scenario import DT, Scenario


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
