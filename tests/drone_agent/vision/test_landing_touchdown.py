"""The lander's last stage: the touchdown gate, range dips, gusts, and candidates close up."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from drone_agent.sim.camera import CameraRenderer
from drone_agent.sim.world import World
from drone_agent.vision.config import (
    DescentProfile,
    LandingConfig,
)
from drone_agent.vision.landing import VehicleSample
from skydrop_contracts.enums import EventKind
from tests.support.narrow import known

from .landing_scenario import DT, Scenario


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
    offsets = []
    for _ in range(10):  # 0.5 s: carried off the pad, held in the air, steered back
        step = sc.run(DT, until_done=False)
        offsets.append(float(np.hypot(*(sc.vehicle.pos[:2] - sc.truth[:2]))))
        assert not step.touchdown
    assert max(offsets) > 0.2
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
    sc.vehicle.wind[:2] = (0.5 * config.kp[0], 0.0)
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
