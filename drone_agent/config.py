"""Settings of ``skydrop-agent``: one typed object, read once in ``main``.

Sources, lowest to highest priority: the defaults below, a TOML config file
(``--config`` or ``SKYDROP_AGENT_CONFIG``), environment variables
``SKYDROP_AGENT_*`` (nested with ``__``, e.g. ``SKYDROP_AGENT_FLIGHT__TAKEOFF_HEIGHT_M=15``),
a ``.env`` file, then command-line flags. Every field is bounded; a bad value
stops the agent at start with a clear message, never mid-flight.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, SecretStr, model_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

from drone_agent.vision.config import LandingConfig
from drone_agent.vision.fisheye import DEFAULT_CALIBRATION_PATH
from skydrop_contracts.link import AGENT_LINK_PATH


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class LinkSettings(_Section):
    """The WebSocket link to the GCS."""

    reconnect_min_s: float = Field(default=0.5, gt=0, le=60, description="first reconnect delay")
    reconnect_max_s: float = Field(
        default=3.0,
        gt=0,
        le=600,
        description="largest reconnect delay (exponential backoff, jittered)",
    )
    ping_interval_s: float = Field(
        default=2.0, gt=0, le=60, description="keepalive ping period; also measures the latency"
    )
    ping_timeout_s: float = Field(
        default=6.0,
        gt=0,
        le=120,
        description="a link whose ping is not answered in time is dropped",
    )
    hello_timeout_s: float = Field(
        default=10.0, gt=0, le=120, description="wait for the GCS's welcome"
    )
    event_resend_s: float = Field(
        default=10.0, gt=0, le=600, description="resend an event not acked within this time"
    )


class LinkLossSettings(_Section):
    """What to do while the GCS link is down (the agent keeps flying either way).

    ``return_home``: if the link has been down longer than ``return_after_s``
    before the parcel drop, return home with the parcel (airborne) or decide
    no-go at the drop (landed). ``continue``: finish the delivery regardless.
    """

    policy: Literal["return_home", "continue"] = "return_home"
    return_after_s: float = Field(default=60.0, gt=0, le=3600)


class FlightSettings(_Section):
    """Mission geometry and flight figures."""

    takeoff_height_m: float = Field(
        default=10.0, ge=2, le=120, description="T(dp): climb this far above the point"
    )
    approach_height_m: float = Field(
        default=10.0,
        ge=2,
        le=120,
        description="L(dp): hover this far above the point before landing",
    )
    acceptance_radius_m: float = Field(
        default=1.0,
        gt=0,
        le=20,
        description="acceptance radius of the approach point over dp_n, where the landing starts",
    )
    # PX4 accepts a waypoint only within this horizontally and NAV_MC_ALT_RAD vertically at
    # once. PX4 main's trajectory (PX4-Autopilot#28507) swings the altitude by metres on a leg
    # whose next item is at another height, so at 1 m a windy leg's waypoint can be missed.
    waypoint_acceptance_radius_m: float = Field(
        default=3.0,
        gt=0,
        le=20,
        description="acceptance radius of the route's waypoints between dp_1 and dp_n",
    )
    cruise_speed_m_s: float = Field(
        default=8.0, gt=0, le=25, description="planning speed for the battery estimate"
    )
    position_land_radius_m: float = Field(
        default=0.3,
        gt=0,
        le=5,
        description="position landing starts the descent within this of the point",
    )
    settle_speed_m_s: float = Field(
        default=0.3, gt=0, le=5, description="... and below this ground speed"
    )
    position_land_estimate_radius_m: float = Field(
        default=5.0,
        ge=0,
        le=50,
        description=(
            "a position landing flies to the vision estimate of the marker only within this of"
            " dp_n; farther it is a lost track, not the pad (0: always dp_n)"
        ),
    )
    phase_timeout_s: float = Field(
        default=600.0, gt=0, le=7200, description="a phase that takes longer fails the delivery"
    )
    mode_switch_retries: int = Field(
        default=5, ge=1, le=20, description="PX4 can refuse the first switch to mission mode: retry"
    )
    mode_switch_wait_s: float = Field(
        default=1.0, gt=0, le=10, description="wait for the autopilot to report the mode"
    )
    arm_retries: int = Field(
        default=15,
        ge=0,
        le=60,
        description="PX4 may refuse to arm for a moment after a landing: retry",
    )
    arm_retry_s: float = Field(default=1.0, gt=0, le=10, description="between arming attempts")
    control_rate_hz: float = Field(
        default=20.0,
        ge=2,
        le=100,
        description="phase update rate (the vision landing runs at landing.setpoint_rate_hz)",
    )


class PreflightSettings(_Section):
    """Pre-flight checks before READY and the drop decision's battery rule."""

    min_satellites: int = Field(default=6, ge=0, le=50)
    start_radius_m: float = Field(
        default=10.0,
        gt=0,
        le=100,
        description="the vehicle and the autopilot's home must both be this close to dp_1",
    )
    settle_s: float = Field(
        default=15.0,
        ge=0,
        le=300,
        description="wait this long for connection, GPS fix and home before failing",
    )
    flight_time_s: float = Field(
        default=21 * 60, gt=0, description="endurance on a full battery (paper: 21 min)"
    )
    overhead_s: float = Field(
        default=120.0,
        ge=0,
        description="takeoffs, landings, marker search: added to the route time",
    )
    battery_reserve_pct: float = Field(
        default=25.0, ge=0, le=90, description="never planned into; the return reserve"
    )
    max_payload_kg: float = Field(default=5.0, gt=0, description="delivery payload (paper: 5 kg)")


class DropSettings(_Section):
    """The go/no-go check before releasing the parcel."""

    landed_range_max_m: float = Field(
        default=0.8, gt=0, le=5, description="range finder must read below this when landed"
    )
    roof_alt_tolerance_m: float = Field(
        default=3.0, gt=0, le=50, description="landed altitude vs dp_n altitude"
    )
    # PX4 opens the gripper at once and answers ACCEPTED only after PD_GRIPPER_TO (3 s); an
    # autopilot running behind real time stretches that. Giving up early reports a parcel
    # that has dropped as still aboard, so the wait is generous: the vehicle is on the ground.
    release_timeout_s: float = Field(
        default=10.0, gt=0, le=60, description="wait for the gripper acknowledgement"
    )
    gripper_instance: int = Field(default=1, ge=0, le=255)


class VisionSettings(_Section):
    """The camera side of the vision landing (its gains and policies are ``landing``)."""

    detector: Literal["ssd", "classical"] = Field(
        default="ssd", description="H-pad detector: the MobileNet-SSD model or the classical one"
    )
    fallback_detector: Literal["classical", "none"] = Field(
        default="classical",
        description="used when the chosen detector cannot load (no SSD model file); none: refuse to start",
    )
    model_path: Path | None = Field(
        default=None,
        description="SSD .onnx file (default: drone_agent/vision/models/ssd_hpad.onnx)",
    )
    verifier_path: Path | None = Field(
        default=None,
        description="the SSD's second stage (default: the int8 "
        "drone_agent/vision/models/h_verifier_int8.onnx; h_verifier.onnx beside it is the float "
        "one, for a CPU where int8 is no faster)",
    )
    detector_threads: int = Field(default=1, ge=1, le=8, description="detector CPU threads")
    calibration: Path = Field(
        default=DEFAULT_CALIBRATION_PATH, description="camera calibration and mount (YAML)"
    )
    camera_latency_s: float = Field(
        default=0.05,
        ge=0,
        le=1,
        description="from exposure to the frame's arrival: each frame is geolocated with the "
        "vehicle's pose of that moment (as ArduPilot's PLND_LAG)",
    )
    home_landing: bool = Field(
        default=True,
        description="L(dp_1) by vision too when a marker is found on the home pad",
    )
    snapshot_timeout_s: float = Field(
        default=3.0, gt=0, le=30, description="wait this long for a frame for a snapshot"
    )
    camera_idle_s: float = Field(
        default=10.0,
        gt=0,
        le=600,
        description="close the camera stream after this long unused (rendering and decoding cost CPU)",
    )


class FenceSettings(_Section):
    """The geofence the agent uploads with each delivery (the GCS's active zones)."""

    breach_action: int = Field(
        default=2,
        ge=0,
        le=5,
        description="PX4's GF_ACTION on a breach: 0 none, 1 warning, 2 hold, 3 return, "
        "4 terminate (motors off), 5 land; the agent yields to whatever PX4 does",
    )


class ObstacleSettings(_Section):
    """What the agent does about an obstacle its forward distance sensor sees en route.

    PX4's collision prevention works only in Position mode, not in the Mission mode the agent
    flies, so the agent itself stops short: something within ``stop_distance_m`` ahead whose
    sideways offset from the course is under ``clearance_m`` makes the vehicle hold and report
    ``obstacle_detected``. ``hold``: then wait for the operator (return home, land, or resume
    once it is gone; a resume with it still ahead holds again). ``return_home``: return at
    once with the parcel. No bypass is flown: one sensor looking ahead cannot tell what lies
    beside or behind the obstacle.
    """

    enabled: bool = Field(default=True, description="watch the forward distance sensor en route")
    policy: Literal["hold", "return_home"] = Field(
        default="hold",
        description="after stopping: hold for the operator, or return home with the parcel",
    )
    stop_distance_m: float = Field(
        default=30.0,
        gt=0,
        le=200,
        description="hold for an obstacle this close ahead: clearance + braking (v²/2a, 4 m at "
        "5 m/s) + a second or two of reaction at cruise speed",
    )
    clearance_m: float = Field(
        default=10.0,
        ge=0,
        le=100,
        description="an obstacle this close to the course line is in the way (the GCS's "
        "horizontal zone buffer)",
    )
    stale_s: float = Field(
        default=1.0, gt=0, le=10, description="ignore a sensor reading older than this"
    )


class TelemetrySettings(_Section):
    rate_hz: float = Field(
        default=4.0, gt=0, le=50, description="telemetry messages per second to the GCS"
    )


class AgentSettings(BaseSettings):
    """Everything ``skydrop-agent`` reads from outside."""

    model_config = SettingsConfigDict(
        env_prefix="SKYDROP_AGENT_",
        env_nested_delimiter="__",
        env_file=".env",
        extra="ignore",
    )

    autopilot_url: str = Field(
        default="udpin://0.0.0.0:14540", description="MAVSDK connection URL of the autopilot"
    )
    gcs_url: str = Field(
        default=f"ws://127.0.0.1:8000{AGENT_LINK_PATH}",
        description="the GCS agent-link WebSocket URL",
    )
    token: SecretStr = Field(
        default=SecretStr(""), description="this vehicle's token, issued by the GCS"
    )
    camera_source: str | None = Field(
        default=None,
        description="camera URI: /dev/videoN, a video file, an MJPEG (http://) or RTSP URL, "
        "render://world.toml (rendered from the reported pose, for PX4 SITL); none: position landings",
    )
    state_dir: Path = Field(
        default=Path("data/agent"), description="outbox and applied commands (SQLite) live here"
    )
    log_level: Literal["debug", "info", "warning", "error"] = "info"
    log_json: bool = False

    link: LinkSettings = LinkSettings()
    link_loss: LinkLossSettings = LinkLossSettings()
    flight: FlightSettings = FlightSettings()
    preflight: PreflightSettings = PreflightSettings()
    drop: DropSettings = DropSettings()
    telemetry: TelemetrySettings = TelemetrySettings()
    fence: FenceSettings = FenceSettings()
    obstacles: ObstacleSettings = ObstacleSettings()
    vision: VisionSettings = VisionSettings()
    #: Gains, descent profile, filter, not-found and lost policies of the vision landing.
    landing: LandingConfig = LandingConfig()

    @model_validator(mode="after")
    def _check(self) -> AgentSettings:
        if not self.gcs_url.startswith(("ws://", "wss://")):
            raise ValueError("gcs_url must be a ws:// or wss:// URL")
        if self.link.reconnect_max_s < self.link.reconnect_min_s:
            raise ValueError("link.reconnect_max_s must be >= link.reconnect_min_s")
        return self


def load_settings(config_file: Path | None = None, **overrides: Any) -> AgentSettings:
    """Build the settings: defaults < config file < environment < ``overrides`` (CLI flags)."""
    file_values: dict[str, Any] = {}
    if config_file is not None:
        try:
            file_values = tomllib.loads(config_file.read_text())
        except (OSError, tomllib.TOMLDecodeError) as exc:
            raise ValueError(f"cannot read config file {config_file}: {exc}") from exc
    env_values = AgentSettings().model_dump(exclude_unset=True)
    merged = _deep_merge(
        _deep_merge(file_values, env_values), {k: v for k, v in overrides.items() if v is not None}
    )
    return AgentSettings.model_validate(merged)


def _deep_merge(base: dict[str, Any], top: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in top.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _deep_merge(out[key], value)
        else:
            out[key] = value
    return out
