"""The truth log: one line per period of simulated time, each on the wall clock too."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from drone_agent.sim.truth import TruthLog


def test_the_truth_log_writes_each_period_with_the_wall_clock(tmp_path: Path) -> None:
    log = TruthLog(tmp_path / "truth.jsonl", period_s=0.25)
    before = time.time()
    for step in range(9):  # steps of 1/8 s: exact in binary, so the periods are too
        sim_s = step / 8

        def snapshot(sim_s: float = sim_s) -> dict[str, Any]:
            return {"time_s": sim_s}

        log.maybe_write(sim_s, snapshot)
    log.close()
    rows = [json.loads(line) for line in (tmp_path / "truth.jsonl").read_text().splitlines()]
    assert [r["time_s"] for r in rows] == [0.0, 0.25, 0.5, 0.75, 1.0]
    walls = [r["wall_time_s"] for r in rows]
    assert before <= walls[0] and walls == sorted(walls) and walls[-1] <= time.time()
