"""The frame a landing keeps its marker estimate L in: the autopilot's, or its own odometry.

PX4's EKF position follows the GPS, and a standalone receiver's error wanders: decimetres
over a 20 s descent (the simulator's: 0.4 m per axis). The camera measures the marker
relative to the vehicle, so in the EKF's frame a marker that stays put has an estimate that
slides with the wander: it is what the paper's RMSE counts (0.48 m in the landing bench,
0.05 m of it the vision's), and a held estimate (unseen marker, blind last metre) slides under
the vehicle.

``EstimateFrame.ODOMETRY`` (the default): from the first sighting of the marker on, once the
vehicle is slow (``ANCHOR_SPEED_M_S``), its position in the landing's frame moves by the EKF's
*velocity* (GPS Doppler and the IMU: it does not wander) times each control step, starting at
the EKF position of that moment. A step's velocity stands for the whole step, so over any
stretch the odometry is off by half a step times the change of velocity between its ends:
nothing from slow to slow, but 6 cm at 20 Hz across the approach's deceleration from 2.5 m/s,
which is why the frames part only when the vehicle is slow. Until then the two frames are the
same, so dp_n (a point in the autopilot's frame) is where the vehicle goes to find the marker.
``EstimateFrame.NAVIGATION`` keeps the EKF's frame throughout.

The odometry frame is as good as the EKF's velocity: an EKF whose velocity follows its
position's corrections drifts with them, never more than the EKF's frame itself. The offset
between the frames (navigation − landing) is kept for the last seconds so that a frame taken
before the control step (a lagging detector) is put in the landing frame as of its exposure;
``to_navigation`` carries L back into the autopilot's frame for a position landing.

"The paper" is the reference paper cited in docs/architecture.md.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from drone_agent.vision.config import EstimateFrame


class LandingFrame:
    #: Control steps of offsets kept: a few seconds at 20 Hz, longer than any detector lags.
    HISTORY = 100
    #: Horizontal speed under which the odometry may start (the approach's is 2.5 m/s).
    ANCHOR_SPEED_M_S = 0.5

    def __init__(self, kind: EstimateFrame) -> None:
        self.kind = kind
        self._started = False  # the marker was found: integrate once the vehicle is slow
        self._odometry = False  # integrating
        self._last: tuple[float, np.ndarray] | None = None  # t, position in the landing frame
        self._offsets: deque[tuple[float, np.ndarray]] = deque(maxlen=self.HISTORY)

    def start_odometry(self) -> None:
        """The marker was found: from the next slow step on, the vehicle moves by its velocity."""
        self._started = self.kind is EstimateFrame.ODOMETRY

    def track(
        self, t_s: float, position_ned_m: np.ndarray, velocity_ned_m_s: np.ndarray
    ) -> np.ndarray:
        """The vehicle's position in the landing frame; once per control step, in time order."""
        position = np.asarray(position_ned_m, np.float64)
        velocity = np.asarray(velocity_ned_m_s, np.float64)
        if self._odometry and self._last is not None:
            t0, p0 = self._last
            # The newest velocity over the step, as the relative filter carries the marker.
            here = p0 + velocity * max(0.0, t_s - t0)
        else:
            here = position.copy()
            self._odometry = self._started and bool(
                np.hypot(*velocity[:2]) <= self.ANCHOR_SPEED_M_S
            )
        self._last = (t_s, here)
        self._offsets.append((t_s, position - here))
        return here

    def offset_at(self, t_s: float) -> np.ndarray:
        """Navigation − landing frame at ``t_s``: linear between control steps, the ends beyond."""
        if not self._offsets:
            return np.zeros(3)
        before = self._offsets[0]
        if t_s <= before[0]:
            return before[1].copy()
        for t, offset in self._offsets:
            if t >= t_s:
                w = (t_s - before[0]) / max(t - before[0], 1e-9)
                return before[1] + w * (offset - before[1])
            before = (t, offset)
        return before[1].copy()

    def to_landing(self, t_s: float, position_ned_m: np.ndarray) -> np.ndarray:
        """A point of the autopilot's frame at ``t_s`` in the landing frame."""
        return np.asarray(position_ned_m, np.float64) - self.offset_at(t_s)

    def to_navigation(self, ned_m: np.ndarray) -> np.ndarray:
        """A point of the landing frame in the autopilot's frame now (where PX4 would fly to it)."""
        offset = self._offsets[-1][1] if self._offsets else np.zeros(3)
        return np.asarray(ned_m, np.float64) + offset
