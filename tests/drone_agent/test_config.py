"""Settings: documented defaults, file < environment < flags, bounds enforced at start."""

from __future__ import annotations

from pathlib import Path

import pytest
from pydantic import ValidationError

from drone_agent.config import AgentSettings, VisionSettings, load_settings
from drone_agent.main import build_detector, main
from drone_agent.vision.detectors.ssd import SsdDetector
from drone_agent.vision.fisheye import CameraCalibration
from drone_agent.vision.verifier import DEFAULT_VERIFIER_PATH, FLOAT_VERIFIER_PATH


def test_defaults_fit_px4_sitl() -> None:
    s = AgentSettings()
    assert s.autopilot_url == "udpin://0.0.0.0:14540"
    assert s.gcs_url.endswith("/api/agent/link")
    assert s.link_loss.policy == "return_home" and s.preflight.max_payload_kg == 5.0


def test_file_then_environment_then_flags(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    cfg = tmp_path / "agent.toml"
    cfg.write_text(
        'gcs_url = "ws://gcs:1/api/agent/link"\n[flight]\ntakeoff_height_m = 12\napproach_height_m = 7\n'
    )
    monkeypatch.setenv("SKYDROP_AGENT_FLIGHT__TAKEOFF_HEIGHT_M", "15")
    monkeypatch.setenv("SKYDROP_AGENT_TOKEN", "tok")
    s = load_settings(cfg, autopilot_url="udpin://0.0.0.0:14541")
    assert s.flight.takeoff_height_m == 15  # environment beats the file
    assert s.flight.approach_height_m == 7  # the file beats the default
    assert s.gcs_url == "ws://gcs:1/api/agent/link"
    assert s.autopilot_url == "udpin://0.0.0.0:14541"  # the flag beats all
    assert s.token.get_secret_value() == "tok"


@pytest.mark.parametrize(
    "bad",
    [
        {"gcs_url": "http://gcs/api/agent/link"},
        {"flight": {"takeoff_height_m": 0.5}},
        {"link": {"reconnect_min_s": 5, "reconnect_max_s": 1}},
        {"link_loss": {"policy": "panic"}},
        {"flight": {"unknown_gain": 1}},
    ],
)
def test_out_of_bounds_values_are_refused(bad: dict[str, object]) -> None:
    with pytest.raises(ValidationError):
        AgentSettings.model_validate(bad)


def test_the_command_exits_with_a_clear_message_on_bad_settings(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[flight]\napproach_height_m = -3\n")
    assert main(["--config", str(cfg)]) == 2
    assert "approach_height_m" in capsys.readouterr().err
    assert main(["--config", str(tmp_path / "missing.toml")]) == 2


def test_a_camera_that_names_nothing_stops_the_agent_at_start(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["--camera", "ftp://camera.local/feed", "--autopilot", "udpin://127.0.0.1:9"]) == 2
    assert "unknown camera source" in capsys.readouterr().err


def test_the_ssd_detector_falls_back_to_the_classical_one_when_its_model_is_missing(
    tmp_path: Path,
) -> None:
    calibration = CameraCalibration.load()
    missing = VisionSettings(detector="ssd", model_path=tmp_path / "none.onnx")
    detector, note = build_detector(missing, calibration)
    assert detector.name == "classical" and note is not None and "none.onnx" in note
    with pytest.raises(ValueError, match="cannot load"):
        build_detector(missing.model_copy(update={"fallback_detector": "none"}), calibration)
    detector, note = build_detector(VisionSettings(detector="classical"), calibration)
    assert (detector.name, note) == ("classical", None)
    no_verifier = VisionSettings(detector="ssd", verifier_path=tmp_path / "none.onnx")
    detector, note = build_detector(no_verifier, calibration)
    assert detector.name == "classical" and note is not None and "none.onnx" in note


def test_the_float_verifier_can_be_chosen_over_the_int8_one() -> None:
    calibration = CameraCalibration.load()
    detector, note = build_detector(VisionSettings(verifier_path=FLOAT_VERIFIER_PATH), calibration)
    assert note is None and isinstance(detector, SsdDetector) and detector.verifier is not None
    assert detector.verifier.path == FLOAT_VERIFIER_PATH
    detector, _ = build_detector(VisionSettings(), calibration)
    assert isinstance(detector, SsdDetector) and detector.verifier is not None
    assert detector.verifier.path == DEFAULT_VERIFIER_PATH


def test_landing_gains_and_policies_come_from_the_agent_settings(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setenv("SKYDROP_AGENT_LANDING__NOT_FOUND_POLICY", "search")
    monkeypatch.setenv("SKYDROP_AGENT_VISION__DETECTOR", "classical")
    settings = load_settings()
    assert settings.landing.not_found_policy.value == "search"
    assert settings.vision.detector == "classical"
    with pytest.raises(ValidationError):
        AgentSettings.model_validate({"landing": {"kp": [0.8, 99]}})
