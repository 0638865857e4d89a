"""Filters over per-frame marker fixes: the paper's "latest fix" and two Kalman filters.

All take fixes in NED (metres) with the lens height they were made from and
return the current estimate; every control step first tells them where the
vehicle is (``predict``). The Kalman filters give a fix a noise that grows with
height (a pixel covers more ground higher up) and reject fixes far outside
their uncertainty (a false detection) unless they keep coming (then the
marker really is there: restart on them).

* ``KalmanFix`` keeps the marker in NED as a point that wanders slowly (the
  vehicle's GPS-based NED frame drifts under it).
* ``RelativeKalman`` keeps the marker *relative to the vehicle*: between
  fixes it moves by the vehicle's velocity (which GPS drift does not bias),
  and a fix measures it as lens offset + GeoLocation, with no position in it.
  The vehicle's position error (GPS drift and noise) then never reaches the
  guidance; when the pad overfills the view near the ground the held estimate
  does not slide with the drift.

"The paper" is the reference paper cited in docs/architecture.md.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from drone_agent.vision.config import EstimateFilter, LandingConfig

#: The vehicle's time and NED position when a fix's frame was taken.
SeenFrom = tuple[float, np.ndarray]


class MarkerFilter(Protocol):
    def predict(self, t_s: float, position_ned_m: np.ndarray, velocity_ned_m_s: np.ndarray) -> None:
        """The vehicle at this control step (before this step's fix, if any)."""
        ...

    def update(
        self, t_s: float, fix_ned_m: np.ndarray, height_m: float, seen_from: SeenFrom | None = None
    ) -> bool:
        """Fold in one fix; False when it was rejected as an outlier.

        ``seen_from``: the vehicle's time and position when the fix's frame was taken, when that
        was before this step (a detector lagging the control loop).
        """
        ...

    @property
    def estimate_ned_m(self) -> np.ndarray | None: ...


class LatestFix:
    """The paper's Algorithm 1: the estimate is the latest fix."""

    def __init__(self) -> None:
        self._estimate: np.ndarray | None = None

    def predict(self, t_s: float, position_ned_m: np.ndarray, velocity_ned_m_s: np.ndarray) -> None:
        """The latest fix does not move."""

    def update(
        self, t_s: float, fix_ned_m: np.ndarray, height_m: float, seen_from: SeenFrom | None = None
    ) -> bool:
        self._estimate = np.asarray(fix_ned_m, np.float64).copy()
        return True

    @property
    def estimate_ned_m(self) -> np.ndarray | None:
        return self._estimate


class KalmanFix:
    """Constant-position Kalman filter on north/east; down is the fixes' running mean."""

    GATE_CHI2 = 13.8  # 99.9 % of a 2-D Gaussian
    RESTART_AFTER = 8  # consecutive rejected fixes that restart the filter on the new position

    def __init__(
        self, process_std_m_s: float, meas_std_m: float, meas_std_per_height: float
    ) -> None:
        self.q = process_std_m_s**2
        self.r0 = meas_std_m
        self.r1 = meas_std_per_height
        self._x: np.ndarray | None = None
        self._p = np.zeros((2, 2))
        self._down = 0.0
        self._n = 0
        self._t = 0.0
        self._rejected = 0

    def _restart(self, t_s: float, z: np.ndarray, r: float, down: float) -> None:
        self._x, self._p, self._t, self._down, self._n, self._rejected = (
            z.copy(),
            np.eye(2) * r,
            t_s,
            down,
            1,
            0,
        )

    def predict(self, t_s: float, position_ned_m: np.ndarray, velocity_ned_m_s: np.ndarray) -> None:
        if self._x is not None:
            self._p = self._p + np.eye(2) * self.q * max(0.0, t_s - self._t)
        self._t = t_s

    def _measured(self, fix: np.ndarray, seen_from: SeenFrom | None) -> np.ndarray:
        """The state the fix measures (north/east): the marker stays put in NED, so an older
        frame's fix measures it now as well."""
        return fix[:2]

    def update(
        self, t_s: float, fix_ned_m: np.ndarray, height_m: float, seen_from: SeenFrom | None = None
    ) -> bool:
        fix = np.asarray(fix_ned_m, np.float64)
        z = self._measured(fix, seen_from)
        r = (self.r0 + self.r1 * max(height_m, 0.0)) ** 2
        if self._x is None:
            self._restart(t_s, z, r, float(fix[2]))
            return True
        s = self._p + np.eye(2) * r
        innov = z - self._x
        if float(innov @ np.linalg.solve(s, innov)) > self.GATE_CHI2:
            self._rejected += 1
            if self._rejected >= self.RESTART_AFTER:
                self._restart(t_s, z, r, float(fix[2]))
                return True
            return False
        self._rejected = 0
        k = self._p @ np.linalg.inv(s)
        self._x = self._x + k @ innov
        self._p = (np.eye(2) - k) @ self._p
        self._n += 1
        self._down += (float(fix[2]) - self._down) / self._n
        return True

    @property
    def estimate_ned_m(self) -> np.ndarray | None:
        if self._x is None:
            return None
        return np.array([self._x[0], self._x[1], self._down])


class RelativeKalman(KalmanFix):
    """The same filter on the marker's offset from the vehicle, carried along by its velocity."""

    def __init__(
        self, process_std_m_s: float, meas_std_m: float, meas_std_per_height: float
    ) -> None:
        super().__init__(process_std_m_s, meas_std_m, meas_std_per_height)
        self._vehicle = np.zeros(2)
        self._velocity = np.zeros(2)

    def predict(self, t_s: float, position_ned_m: np.ndarray, velocity_ned_m_s: np.ndarray) -> None:
        if self._x is not None:
            self._x = self._x - np.asarray(velocity_ned_m_s, np.float64)[:2] * max(
                0.0, t_s - self._t
            )
        super().predict(t_s, position_ned_m, velocity_ned_m_s)
        self._vehicle = np.asarray(position_ned_m, np.float64)[:2].copy()
        self._velocity = np.asarray(velocity_ned_m_s, np.float64)[:2].copy()

    def _measured(self, fix: np.ndarray, seen_from: SeenFrom | None) -> np.ndarray:
        if seen_from is None:
            return fix[:2] - self._vehicle
        # The offset when the frame was taken, carried to now by the velocity: positions of two
        # instants would bring the GPS noise between them back in.
        seen_t, seen_position = seen_from
        return fix[:2] - seen_position[:2] - self._velocity * max(0.0, self._t - seen_t)

    @property
    def estimate_ned_m(self) -> np.ndarray | None:
        rel = super().estimate_ned_m
        if rel is None:
            return None
        return np.array([self._vehicle[0] + rel[0], self._vehicle[1] + rel[1], rel[2]])


def make_filter(config: LandingConfig) -> MarkerFilter:
    if config.filter is EstimateFilter.NONE:
        return LatestFix()
    if config.filter is EstimateFilter.RELATIVE:
        return RelativeKalman(
            config.filter_process_std_m_s,
            config.filter_meas_std_m,
            config.filter_meas_std_per_height,
        )
    return KalmanFix(
        config.filter_process_std_m_s, config.filter_meas_std_m, config.filter_meas_std_per_height
    )
