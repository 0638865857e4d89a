"""The closed-loop landing bench's command: one run end to end, its JSON, its refusals."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from drone_agent.sim.camera import Scene
from drone_agent.sim.world import World
from drone_agent.vision.config import LandingConfig
from drone_agent.vision.detectors import Detection, Detector
from drone_agent.vision.detectors.ssd import DEFAULT_MODEL_PATH
from drone_agent.vision.fisheye import CameraCalibration
from drone_agent.vision.lab import autopilot_bench, landing_bench, landing_figures, landing_run
from tests.drone_agent.sim.conftest import sim_process


def test_one_run_lands_on_the_marker_and_ends_with_the_figures(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    figure = tmp_path / "fig7.png"
    argv = ["--runs", "1", "--seed", "3", "--figure", str(figure)]
    # The committed SSD named as a candidate would be, at its own operating point.
    candidate = ["--model", str(DEFAULT_MODEL_PATH), "--operating-point", "0.98", "2", "0.4"]
    assert landing_bench.main([*argv, *candidate, "--set", "acquire_timeout_s=12"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    for key in (
        "touchdown_error_mean_m",
        "touchdown_error_p95_m",
        "touchdown_error_max_m",
        "paper_rmse_m",
        "true_rmse_m",
        "detection_rate",
        "runs_on_marker",
        "runs",
    ):
        assert key in out
    assert out["runs"] == 1 and out["runs_on_marker"] == 1
    assert out["touchdown_error_max_m"] < 0.3
    assert 0.0 < out["true_rmse_m"] < 0.3
    assert out["settings"] == {"acquire_timeout_s": 12} and out["latency_steps"] == 1
    assert out["model"] == str(DEFAULT_MODEL_PATH) and out["verifier"] is None
    assert out["operating_point"] == [0.98, 2.0, 0.4]
    bands = {(b["from_m"], b["to_m"]): b for b in out["height_bands"]}
    low, high = bands[(1.0, 3.0)], bands[(6.0, 11.0)]
    assert low["fixes"] > 0 and high["fixes"] > 0
    # Below 3 m a pixel covers a few millimetres: the estimate is far better than from 10 m.
    assert low["estimate_rmse_m"] < 0.1
    assert bands[(0.0, 0.5)]["fix_rmse_m"] is None  # below the blind height nothing is measured
    assert figure.stat().st_size > 10_000


def _run(
    heights: list[float], fixes: list[float], steps: list[float], estimates: list[float]
) -> landing_run.RunResult:
    scn = landing_run.Scenario.draw(0)
    figures = dict(
        paper_rmse_m=0.1,
        paper_rmse_nav_free_m=0.1,
        paper_rmse_autopilot_frame_m=0.1,
        true_rmse_m=0.1,
    )
    return landing_run.RunResult(
        scn,
        scn.design,
        True,
        False,
        0.1,
        True,
        20.0,
        1.0,
        **figures,
        fix_true_rmse_m=0.1,
        heights=heights,
        fix_errors=fixes,
        estimate_heights=steps,
        estimate_errors=estimates,
    )


def test_height_bands_pool_every_run_by_height() -> None:
    runs = [
        _run([8.0, 2.0], [0.3, 0.1], [8.0, 2.0, 0.2], [0.4, 0.2, 0.1]),
        _run([2.5], [0.1], [2.5], [0.0]),
    ]
    bands = {(b["from_m"], b["to_m"]): b for b in landing_figures.height_bands(runs)}
    assert bands[(1.0, 3.0)]["estimate_rmse_m"] == pytest.approx((0.04 / 2) ** 0.5, abs=1e-4)
    assert bands[(1.0, 3.0)]["fix_rmse_m"] == pytest.approx(0.1)
    assert (bands[(1.0, 3.0)]["steps"], bands[(1.0, 3.0)]["fixes"]) == (2, 2)
    assert bands[(0.0, 0.5)]["estimate_rmse_m"] == pytest.approx(0.1)
    assert (bands[(0.0, 0.5)]["fixes"], bands[(0.0, 0.5)]["fix_rmse_m"]) == (0, None)
    assert (bands[(3.0, 6.0)]["steps"], bands[(3.0, 6.0)]["estimate_rmse_m"]) == (0, None)


@pytest.mark.parametrize(
    "bad",
    [
        ["--runs", "0"],
        ["--gnss", "dgps"],
        ["--set", "no_such_setting=1"],
        ["--set", "acquire_timeout_s"],
        ["--set", "acquire_timeout_s=-3"],
        ["--latency-steps", "-1"],
        ["--operating-point", "1", "2", "0.4"],
        ["--operating-point", "0.98", "0.5", "0.4"],
        ["--operating-point", "0.98", "2"],
    ],
)
def test_bad_arguments_are_refused(bad: list[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        landing_bench.main(bad)
    assert exc.value.code == 2


def test_a_missing_candidate_model_is_an_error_before_any_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    missing = tmp_path / "nope.onnx"
    assert landing_bench.main(["--model", str(missing), "--figure", str(tmp_path / "f.png")]) == 2
    assert "nope.onnx" in capsys.readouterr().err
    assert not (tmp_path / "f.png").exists()


class _Blind(Detector):
    """A camera that never sees the pad: the subject here is the bench's fallback, not vision."""

    name = "blind"

    def detect(self, image_bgr: np.ndarray) -> list[Detection]:
        return []


def test_a_run_that_never_finds_the_marker_ends_in_a_position_landing_on_dp_n() -> None:
    config = LandingConfig(acquire_timeout_s=3.0)
    scn = landing_run.Scenario.draw(5)
    r = landing_run.run_one(scn, World.load(), CameraCalibration.load(), _Blind(), config)
    assert r.gave_up and r.landed
    assert r.detection_rate == 0.0 and not r.estimate_errors
    # Flown to the ground over dp_n: off by the GPS's wander since dp_n was taken, not the 0-8 m
    # the run started off the marker.
    assert r.touchdown_error_m < 1.0
    assert r.time_to_land_s > 3.0 + 10.0 / landing_run.PX4_LAND_SPEED_M_S * 0.9


def _world_with_pad(design: str, seed: int) -> tuple[World, Scene]:
    world = World.load()
    pad = dataclasses.replace(world.marker("destination"), design=design)
    world = dataclasses.replace(world, markers=(pad,))
    return world, Scene.from_world(world, seed)


def _roof_luminance(scene: Scene) -> float:
    return float(cv2.cvtColor(scene.buildings[0].roof_levels[-1], cv2.COLOR_BGR2GRAY).mean())


def test_a_bare_h_is_painted_to_contrast_with_its_roof_and_a_pad_keeps_its_design() -> None:
    # Scenario seeds whose roof is light (a membrane, 246) and dark (tar, 43): seed 3's runs 49, 40.
    light_world, light = _world_with_pad("h_bare_border", 300049)
    dark_world, dark = _world_with_pad("h_bare_border", 300040)
    assert _roof_luminance(light) > 200 and _roof_luminance(dark) < 60
    assert landing_run.contrasting_paint("h_bare_border", light, light_world) == (
        "h_bare_inverse_border"
    )
    assert landing_run.contrasting_paint("h_bare_border", dark, dark_world) == "h_bare_border"
    assert (
        landing_run.contrasting_paint("h_bare_inverse_border", dark, dark_world) == "h_bare_border"
    )
    # A pad with its own background shows on any roof: as named.
    square_world, square = _world_with_pad("h_square", 300049)
    assert landing_run.contrasting_paint("h_square", square, square_world) == "h_square"


@pytest.mark.slow
def test_the_autopilot_bench_flies_the_agents_landings_on_an_autopilot_over_mavlink(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """``--autopilot``: the agent's controller, MAVSDK adapter and render:// camera on a
    running autopilot (here skydrop-sim, as PX4 SITL would be): a delivery's two landings,
    the destination pad's and the home pad's, each on its pad, in the table and the JSON."""
    flat = Path(__file__).parents[4] / "drone_agent" / "sim" / "worlds" / "flat.toml"
    with sim_process(
        "--world", str(flat), "--gps-noise", "0", "--gps-drift", "0", speed=4.0
    ) as sim:
        url = sim.api_url
        assert landing_bench.main(["--autopilot", url, "--runs", "2"]) == 0
    out = capsys.readouterr().out
    summary = json.loads(out.strip().splitlines()[-1])
    assert (summary["runs"], summary["on_pad"]) == (2, 2), out[-2000:]
    assert summary["by_vision"] == 2
    assert summary["max_m"] < autopilot_bench.PAD_SIZE_M / 2
    assert " destination " in out and " home " in out
