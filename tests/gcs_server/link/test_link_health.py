"""Link health from telemetry seq gaps, and the presence rule."""

from __future__ import annotations

import pytest

from gcs_server.link.presence import presence_status
from gcs_server.link.stats import LinkStats
from skydrop_contracts.enums import VehicleStatus


def test_loss_rate_and_transit_from_seq_gaps() -> None:
    stats = LinkStats(window_s=10.0)
    # 10 Hz for 5 s, every 4th message lost.
    for seq in range(50):
        if seq % 4 != 3:
            stats.add(now_s=seq * 0.1, seq=seq, transit_ms=20.0 + seq % 2)
    figures = stats.figures(now_s=4.9)
    assert figures.loss_pct == pytest.approx(100 * 12 / 50)
    assert figures.rate_hz == pytest.approx(7.5, rel=0.05)
    assert figures.transit_ms is not None and 20.0 <= figures.transit_ms <= 21.0


def test_window_forgets_old_samples_and_restarted_counters() -> None:
    stats = LinkStats(window_s=2.0)
    stats.add(0.0, 0, 5.0)
    stats.add(0.1, 10, 5.0)  # 9 lost
    assert stats.figures(0.1).loss_pct == pytest.approx(100 * 9 / 11)
    assert stats.figures(5.0).loss_pct is None  # the window is empty again
    stats.add(5.0, 100, 5.0)
    stats.add(5.1, 0, 5.0)  # the agent reconnected: its counter starts over
    stats.add(5.2, 1, 5.0)
    assert stats.figures(5.2).loss_pct == 0.0


@pytest.mark.parametrize(
    ("connected", "silent_s", "expected"),
    [
        (True, 0.5, VehicleStatus.ONLINE),
        (True, 3.5, VehicleStatus.STALE),
        (True, 15.5, VehicleStatus.OFFLINE),  # half-open socket
        (False, 0.0, VehicleStatus.OFFLINE),
    ],
)
def test_presence(connected: bool, silent_s: float, expected: VehicleStatus) -> None:
    assert presence_status(connected, silent_s, stale_after_s=3.0, offline_after_s=15.0) is expected
