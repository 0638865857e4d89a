"""The flight battery: a 12S 16 000 mAh Li-Po that lasts the paper's 21 minutes in hover.

The draw scales with the collective thrust as rotor power does (``P ∝ T^1.5``),
calibrated so that hovering the default vehicle (``AirframeConfig``: 9.8 kg +
5 kg parcel) empties ``capacity_mah`` in ``hover_endurance_min``. The terminal
voltage is the cells' open-circuit curve at the remaining charge minus the
internal-resistance sag. ``remaining`` is what PX4 estimates and reports
(BATTERY_STATUS.battery_remaining, 0..1 here).

"The paper" is the reference paper cited in docs/architecture.md.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

from drone_agent.sim.airframe import GRAVITY_M_S2, AirframeConfig

#: Li-Po open-circuit voltage per cell against state of charge (0..1).
_OCV_CURVE = (
    (0.0, 3.50),
    (0.05, 3.60),
    (0.10, 3.68),
    (0.25, 3.75),
    (0.50, 3.85),
    (0.75, 3.98),
    (0.90, 4.10),
    (1.0, 4.20),
)


class BatteryConfig(BaseModel):
    """Part of the ``[vehicle]`` section (``battery_*`` keys)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    cells: int = Field(default=12, ge=1, le=24)
    capacity_mah: float = Field(default=16000.0, gt=0.0)
    hover_endurance_min: float = Field(
        default=21.0, gt=0.0, description="hover time of the default vehicle"
    )
    internal_resistance_ohm: float = Field(default=0.025, ge=0.0)
    avionics_current_a: float = Field(default=0.6, ge=0.0, description="draw when disarmed")
    idle_current_a: float = Field(default=3.0, ge=0.0, description="armed at idle thrust")
    initial_remaining: float = Field(default=1.0, gt=0.0, le=1.0)


class Battery:
    def __init__(self, config: BatteryConfig, airframe: AirframeConfig) -> None:
        self.config = config
        hover_thrust_n = (airframe.mass_empty_kg + airframe.payload_kg) * GRAVITY_M_S2
        self._hover_fraction = hover_thrust_n / airframe.max_thrust_n
        self._hover_current_a = (config.capacity_mah / 1000.0) / (config.hover_endurance_min / 60.0)
        self.consumed_mah = (1.0 - config.initial_remaining) * config.capacity_mah
        self.current_a = config.avionics_current_a

    def step(self, dt: float, armed: bool, thrust_fraction: float) -> None:
        c = self.config
        if not armed:
            current = c.avionics_current_a
        else:
            ratio = max(thrust_fraction, 0.0) / self._hover_fraction
            current = max(c.idle_current_a, self._hover_current_a * ratio**1.5)
        self.current_a = current
        self.consumed_mah = min(c.capacity_mah, self.consumed_mah + current * dt / 3.6)

    @property
    def remaining(self) -> float:
        return max(0.0, 1.0 - self.consumed_mah / self.config.capacity_mah)

    @property
    def cell_voltage_v(self) -> float:
        soc = self.remaining
        for (s0, v0), (s1, v1) in zip(_OCV_CURVE, _OCV_CURVE[1:], strict=False):
            if soc <= s1:
                ocv = v0 + (v1 - v0) * (soc - s0) / (s1 - s0)
                break
        else:
            ocv = _OCV_CURVE[-1][1]
        return ocv - self.current_a * self.config.internal_resistance_ohm / self.config.cells

    @property
    def voltage_v(self) -> float:
        return self.cell_voltage_v * self.config.cells

    def time_remaining_s(self) -> float:
        if self.current_a <= 0.0:
            return 0.0
        left_mah = self.config.capacity_mah - self.consumed_mah
        return left_mah * 3.6 / self.current_a
