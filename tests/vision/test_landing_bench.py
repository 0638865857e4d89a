"""The closed-loop landing bench's command: one run end to end, its JSON, its refusals."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from drone_agent.vision import landing_bench


def test_one_run_lands_on_the_marker_and_ends_with_the_figures(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    figure = tmp_path / "fig7.png"
    assert landing_bench.main(["--runs", "1", "--seed", "3", "--figure", str(figure)]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    for key in (
        "touchdown_error_mean_m",
        "touchdown_error_p95_m",
        "touchdown_error_max_m",
        "paper_rmse_m",
        "true_rmse_m",
        "detection_rate",
        "runs_on_marker",
        "runs",
    ):
        assert key in out
    assert out["runs"] == 1 and out["runs_on_marker"] == 1
    assert out["touchdown_error_max_m"] < 0.3
    assert 0.0 < out["true_rmse_m"] < 0.3
    assert figure.stat().st_size > 10_000


@pytest.mark.parametrize("bad", [["--runs", "0"], ["--gps-drift-m", "-1"]])
def test_bad_arguments_are_refused(bad: list[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        landing_bench.main(bad)
    assert exc.value.code == 2
