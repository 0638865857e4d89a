"""Wind: a steady mean plus gusts, seeded and stepped with the simulation clock.

The gusts are first-order Gauss-Markov processes per axis (the low-order form of
the Dryden turbulence model): each component relaxes toward zero with time
constant ``gust_time_constant_s`` and is driven by white noise so that its
standard deviation stays ``gust_std_m_s`` (vertical gusts at half that).
``WindModel.step(dt)`` advances the gusts and returns the wind velocity in NED,
m/s (the velocity of the air, i.e. where the wind blows *to*); the vehicle
model feels the air-relative velocity through its drag.

``from_direction_deg`` is meteorological: the direction the wind comes FROM,
clockwise from north (a 270° wind blows from the west toward the east).

"The paper" is the reference paper cited in docs/architecture.md.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

from pydantic import BaseModel, ConfigDict, Field

from drone_agent.sim.rotation import Vec3


class WindConfig(BaseModel):
    """The ``[wind]`` section of a world file."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    speed_m_s: float = Field(
        default=0.0, ge=0.0, le=10.0, description="mean wind speed (the paper's endurance: 10 m/s)"
    )
    from_direction_deg: float = Field(
        default=270.0, description="direction the wind comes from, clockwise from north"
    )
    gust_std_m_s: float = Field(
        default=0.0, ge=0.0, le=5.0, description="gust standard deviation per horizontal axis"
    )
    gust_time_constant_s: float = Field(default=2.0, gt=0.0, description="gust correlation time")


@dataclass
class WindModel:
    config: WindConfig
    rng: random.Random

    def __post_init__(self) -> None:
        to_rad = math.radians(self.config.from_direction_deg + 180.0)
        self._mean: Vec3 = (
            self.config.speed_m_s * math.cos(to_rad),
            self.config.speed_m_s * math.sin(to_rad),
            0.0,
        )
        self._gust = [0.0, 0.0, 0.0]

    @classmethod
    def calm(cls) -> WindModel:
        return cls(WindConfig(), random.Random(0))

    @property
    def mean_ned_m_s(self) -> Vec3:
        return self._mean

    @property
    def velocity_ned_m_s(self) -> Vec3:
        """Current air velocity (mean + gust), NED m/s."""
        g = self._gust
        return (self._mean[0] + g[0], self._mean[1] + g[1], self._mean[2] + g[2])

    def step(self, dt: float) -> Vec3:
        std = self.config.gust_std_m_s
        if std > 0.0 and dt > 0.0:
            a = math.exp(-dt / self.config.gust_time_constant_s)
            b = math.sqrt(1.0 - a * a)
            g = self._gust
            gauss = self.rng.gauss
            g[0] = a * g[0] + b * std * gauss(0.0, 1.0)
            g[1] = a * g[1] + b * std * gauss(0.0, 1.0)
            g[2] = a * g[2] + b * 0.5 * std * gauss(0.0, 1.0)
        return self.velocity_ned_m_s
