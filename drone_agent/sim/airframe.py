"""The simulated airframe and its PX4 position-controller parameters.

``AirframeConfig`` is the ``[vehicle]`` section of a simulator config (mass, thrust, drag,
gear); ``ControlLimits`` are PX4's ``MPC_*`` parameters the position controller in
``physics.py`` uses, read from the simulated autopilot's parameters.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from pydantic import BaseModel, ConfigDict, Field

GRAVITY_M_S2 = 9.80665  # PX4's CONSTANTS_ONE_G


class AirframeConfig(BaseModel):
    """The ``[vehicle]`` section: the paper's delivery hexacopter by default."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    mass_empty_kg: float = Field(
        default=9.8, gt=0.0, description="airframe with battery, no parcel"
    )
    payload_kg: float = Field(default=5.0, ge=0.0, description="parcel in the cargo box at start")
    max_takeoff_mass_kg: float = Field(default=22.0, gt=0.0)
    thrust_to_weight_at_mtow: float = Field(
        default=2.0, gt=1.0, description="max thrust / (MTOW g)"
    )
    drag_coefficient_kg_m: float = Field(
        default=0.47, ge=0.0, description="F = -c |v_air| v_air, N/(m/s)^2"
    )
    gear_height_m: float = Field(
        default=0.30, ge=0.0, description="centre of mass above the surface when landed"
    )
    attitude_time_constant_s: float = Field(
        default=0.12, gt=0.0, description="tilt response to a new thrust direction"
    )
    max_tilt_rate_deg_s: float = Field(default=200.0, gt=0.0)
    yaw_p: float = Field(default=2.8, gt=0.0, description="MC_YAW_P")

    @property
    def max_thrust_n(self) -> float:
        return self.thrust_to_weight_at_mtow * self.max_takeoff_mass_kg * GRAVITY_M_S2


@dataclass(frozen=True)
class ControlLimits:
    """PX4 position-controller parameters (PX4 1.15 defaults); names follow the PX4 params."""

    xy_p: float = 0.95  # MPC_XY_P
    z_p: float = 1.0  # MPC_Z_P
    xy_vel_p: float = 1.8  # MPC_XY_VEL_P_ACC
    xy_vel_i: float = 0.4  # MPC_XY_VEL_I_ACC
    xy_vel_d: float = 0.2  # MPC_XY_VEL_D_ACC
    z_vel_p: float = 4.0  # MPC_Z_VEL_P_ACC
    z_vel_i: float = 2.0  # MPC_Z_VEL_I_ACC
    xy_vel_max_m_s: float = 12.0  # MPC_XY_VEL_MAX
    z_vel_max_up_m_s: float = 3.0  # MPC_Z_VEL_MAX_UP
    z_vel_max_dn_m_s: float = 1.5  # MPC_Z_VEL_MAX_DN
    acc_hor_m_s2: float = 3.0  # MPC_ACC_HOR
    acc_up_m_s2: float = 4.0  # MPC_ACC_UP_MAX
    acc_down_m_s2: float = 3.0  # MPC_ACC_DOWN_MAX
    tilt_max_rad: float = math.radians(45.0)  # MPC_TILTMAX_AIR
    yaw_rate_max_rad_s: float = math.radians(45.0)  # MPC_YAWRAUTO_MAX

    @classmethod
    def from_params(cls, params: Mapping[str, float]) -> ControlLimits:
        """Build from a PX4 parameter mapping (missing names keep the defaults)."""
        values: dict[str, float] = {}
        for name, px4_name in _LIMIT_PARAMS.items():
            if px4_name in params:
                value = float(params[px4_name])
                values[name] = (
                    math.radians(value)
                    if name.endswith("_rad") or name.endswith("_rad_s")
                    else value
                )
        return cls(**values)


#: ControlLimits field -> PX4 parameter (angles: PX4 in degrees, here radians).
_LIMIT_PARAMS = {
    "xy_p": "MPC_XY_P",
    "z_p": "MPC_Z_P",
    "xy_vel_p": "MPC_XY_VEL_P_ACC",
    "xy_vel_i": "MPC_XY_VEL_I_ACC",
    "xy_vel_d": "MPC_XY_VEL_D_ACC",
    "z_vel_p": "MPC_Z_VEL_P_ACC",
    "z_vel_i": "MPC_Z_VEL_I_ACC",
    "xy_vel_max_m_s": "MPC_XY_VEL_MAX",
    "z_vel_max_up_m_s": "MPC_Z_VEL_MAX_UP",
    "z_vel_max_dn_m_s": "MPC_Z_VEL_MAX_DN",
    "acc_hor_m_s2": "MPC_ACC_HOR",
    "acc_up_m_s2": "MPC_ACC_UP_MAX",
    "acc_down_m_s2": "MPC_ACC_DOWN_MAX",
    "tilt_max_rad": "MPC_TILTMAX_AIR",
    "yaw_rate_max_rad_s": "MPC_YAWRAUTO_MAX",
}
