"""The simulator's settings: the world file's own sections, then command-line flags.

A world file (TOML or YAML, ``worlds/default.toml``) holds the geometry
(``world.py``) and, optionally, the simulator's sections::

    [vehicle]            # AirframeConfig fields, battery_* = BatteryConfig fields,
    mass_empty_kg = 9.8  # health_checks_s, start_yaw_deg
    battery_capacity_mah = 16000
    [vehicle.params]     # PX4 parameter overrides
    MPC_XY_CRUISE = 8.0
    [wind]               # WindConfig
    speed_m_s = 5.0
    [noise]              # NoiseConfig
    gps_fix = true
    [camera]             # CameraSettings (+ CameraEffects fields under [camera.effects])
    enabled = true
    [obstacle_sensor]    # ObstacleSensorConfig: the forward distance sensor
    fov_deg = 60.0

Flags win over the file; ``PX4_SIM_SPEED_FACTOR`` (as PX4 SITL reads it) sets
the speed factor when no flag does. Ports follow PX4 SITL's instance scheme
unless given: GCS link 18570+i -> 14550, API link 14580+i -> 14540+i, system
id i+1.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from drone_agent.sim.airframe import AirframeConfig
from drone_agent.sim.battery import BatteryConfig
from drone_agent.sim.camera import CameraEffects
from drone_agent.sim.obstacles import ObstacleSensorConfig
from drone_agent.sim.sensors import NoiseConfig
from drone_agent.sim.vehicle import VehicleSetup
from drone_agent.sim.wind import WindConfig
from drone_agent.sim.world import DEFAULT_WORLD_PATH, load_world_file
from drone_agent.vision.fisheye import DEFAULT_CALIBRATION_PATH


class CameraSettings(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    enabled: bool = True
    http_port: int = Field(default=0, ge=0, le=65535, description="0: pick a free port")
    fps: float = Field(default=30.0, gt=0.0, le=30.0)
    jpeg_quality: int = Field(default=85, ge=5, le=100)
    calibration: Path = DEFAULT_CALIBRATION_PATH  # the *true* lens; the agent may use another
    calibration_error: bool = Field(
        default=False, description="jitter the true calibration (seeded)"
    )
    effects: CameraEffects = Field(default_factory=CameraEffects)


class LinkSettings(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    instance: int = Field(default=0, ge=0, le=200)
    system_id: int | None = Field(default=None, ge=1, le=250)
    gcs_local_port: int | None = Field(default=None, ge=1, le=65535)
    gcs_remote_port: int = Field(default=14550, ge=1, le=65535)
    api_local_port: int | None = Field(default=None, ge=1, le=65535)
    api_remote_port: int | None = Field(default=None, ge=1, le=65535)
    gcs_link: bool = True

    @property
    def resolved_system_id(self) -> int:
        return self.system_id if self.system_id is not None else self.instance + 1

    @property
    def ports(self) -> dict[str, int]:
        i = self.instance
        return {
            "gcs_local": self.gcs_local_port or 18570 + i,
            "gcs_remote": self.gcs_remote_port,
            "api_local": self.api_local_port or 14580 + i,
            "api_remote": self.api_remote_port or (14540 + i if i <= 9 else 14549),
        }


class SimSettings(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    world_path: Path = DEFAULT_WORLD_PATH
    seed: int = 0
    speed_factor: float = Field(default=1.0, gt=0.0, le=50.0)
    step_s: float = Field(default=0.01, gt=0.0, le=0.05, description="simulated time per loop step")
    home_lat: float | None = Field(
        default=None, ge=-90.0, le=90.0, description="boot position; default: the world origin"
    )
    home_lon: float | None = Field(default=None, ge=-180.0, le=180.0)
    start_yaw_deg: float = 0.0
    health_checks_s: float = Field(default=10.0, ge=0.0)
    airframe: AirframeConfig = Field(default_factory=AirframeConfig)
    battery: BatteryConfig = Field(default_factory=BatteryConfig)
    wind: WindConfig = Field(default_factory=WindConfig)
    noise: NoiseConfig = Field(default_factory=NoiseConfig)
    camera: CameraSettings = Field(default_factory=CameraSettings)
    obstacle_sensor: ObstacleSensorConfig = Field(default_factory=ObstacleSensorConfig)
    link: LinkSettings = Field(default_factory=LinkSettings)
    params: dict[str, float] = Field(default_factory=dict)
    truth_port: int | None = Field(
        default=0, ge=0, le=65535, description="HTTP JSON truth; 0: free port; None: off"
    )
    truth_log: Path | None = None

    def vehicle_setup(self, start_north_m: float, start_east_m: float) -> VehicleSetup:
        params = dict(self.params)
        params.setdefault("MAV_SYS_ID", self.link.resolved_system_id)
        if self.speed_factor != 1.0:
            # PX4 SITL's rcS stretches the link-loss timeouts by the speed factor.
            params.setdefault("COM_OF_LOSS_T", 0.5 * self.speed_factor)
            params.setdefault("COM_DL_LOSS_T", round(10 * self.speed_factor))
        return VehicleSetup(
            airframe=self.airframe,
            battery=self.battery,
            noise=self.noise,
            wind=self.wind,
            start_north_m=start_north_m,
            start_east_m=start_east_m,
            start_yaw_deg=self.start_yaw_deg,
            health_checks_s=self.health_checks_s,
            params=params,
            obstacle_sensor=self.obstacle_sensor,
        )


def settings_from_file(path: Path, overrides: dict[str, Any]) -> SimSettings:
    """The world file's simulator sections, then ``overrides`` (flags) on top; raises ValueError."""
    data = load_world_file(path)
    vehicle = dict(data.get("vehicle", {}) or {})
    fields: dict[str, Any] = {"world_path": path}
    fields["params"] = vehicle.pop("params", {}) or {}
    battery = {
        k.removeprefix("battery_"): vehicle.pop(k)
        for k in list(vehicle)
        if k.startswith("battery_")
    }
    for key in ("health_checks_s", "start_yaw_deg"):
        if key in vehicle:
            fields[key] = vehicle.pop(key)
    fields.update(airframe=vehicle, battery=battery)
    for section in ("wind", "noise", "camera", "obstacle_sensor"):
        if section in data:
            fields[section] = data[section]
    merged = _deep_merge(fields, overrides)
    return SimSettings.model_validate(merged)


def _deep_merge(base: dict[str, Any], top: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in top.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _deep_merge(out[key], value)
        elif isinstance(value, dict) and hasattr(out.get(key), "model_dump"):
            out[key] = _deep_merge(out[key].model_dump(), value)
        else:
            out[key] = value
    return out
