"""Health of one agent link measured from its telemetry: rate, loss from seq gaps, transit time."""

from __future__ import annotations

import statistics
from collections import deque
from dataclasses import dataclass

#: Length of the window link health is measured over, s.
WINDOW_S = 10.0


@dataclass(frozen=True, slots=True)
class LinkFigures:
    rate_hz: float | None
    loss_pct: float | None
    transit_ms: float | None


class LinkStats:
    """A sliding window over the telemetry of one connection.

    ``Telemetry.seq`` counts per connection, so loss is the share of seq
    numbers missing between the first and last sample of the window; a seq
    that goes backwards means the agent restarted its counter and the window
    starts over.
    """

    def __init__(self, window_s: float = WINDOW_S) -> None:
        self.window_s = window_s
        # (GCS monotonic receive time s, seq, transit ms)
        self._samples: deque[tuple[float, int, float]] = deque()

    def add(self, now_s: float, seq: int, transit_ms: float) -> None:
        if self._samples and seq <= self._samples[-1][1]:
            self._samples.clear()
        self._samples.append((now_s, seq, transit_ms))
        self._trim(now_s)

    def figures(self, now_s: float) -> LinkFigures:
        self._trim(now_s)
        samples = self._samples
        if not samples:
            return LinkFigures(rate_hz=None, loss_pct=None, transit_ms=None)
        transit = statistics.median(sample[2] for sample in samples)
        if len(samples) < 2:
            return LinkFigures(rate_hz=None, loss_pct=None, transit_ms=transit)
        expected = samples[-1][1] - samples[0][1] + 1
        loss = 100.0 * (expected - len(samples)) / expected
        span_s = samples[-1][0] - samples[0][0]
        rate = (len(samples) - 1) / span_s if span_s > 0 else None
        return LinkFigures(rate_hz=rate, loss_pct=loss, transit_ms=transit)

    def _trim(self, now_s: float) -> None:
        while self._samples and self._samples[0][0] < now_s - self.window_s:
            self._samples.popleft()
