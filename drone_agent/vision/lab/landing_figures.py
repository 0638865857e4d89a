"""The bench's figures over many runs: the summary, the RMSE per band of height, Figure 7.

"The paper" is the reference paper cited in docs/architecture.md.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from drone_agent.vision.lab.landing_run import RunResult


def summarize(results: list[RunResult]) -> dict[str, float | int]:
    errs = np.array([r.touchdown_error_m for r in results])

    def mean(key: str) -> float:
        vals = [getattr(r, key) for r in results if math.isfinite(getattr(r, key))]
        return round(float(np.mean(vals)), 4) if vals else float("nan")

    return {
        "runs": len(results),
        "runs_on_marker": sum(r.on_marker for r in results),
        "runs_gave_up": sum(r.gave_up for r in results),
        "touchdown_error_mean_m": round(float(errs.mean()), 4),
        "touchdown_error_p95_m": round(float(np.percentile(errs, 95)), 4),
        "touchdown_error_max_m": round(float(errs.max()), 4),
        "paper_rmse_m": mean("paper_rmse_m"),
        "paper_rmse_nav_free_m": mean("paper_rmse_nav_free_m"),
        "paper_rmse_autopilot_frame_m": mean("paper_rmse_autopilot_frame_m"),
        "true_rmse_m": mean("true_rmse_m"),
        "per_frame_true_rmse_m": mean("fix_true_rmse_m"),
        "detection_rate": mean("detection_rate"),
        "time_to_land_mean_s": mean("time_to_land_s"),
    }


HEIGHT_BANDS_M = ((0.0, 0.5), (0.5, 1.0), (1.0, 3.0), (3.0, 6.0), (6.0, 11.0))


def height_bands(results: list[RunResult]) -> list[dict[str, float | int | None]]:
    """RMSE of the estimate L and of the per-frame fixes per band of height, over all runs' steps.

    A band with no step (or no fix: below the blind height) has ``None`` for its RMSE.
    """

    def band_rmse(h: list[float], e: list[float], lo: float, hi: float) -> tuple[float | None, int]:
        x = np.asarray(e)[(np.asarray(h) >= lo) & (np.asarray(h) < hi)] if h else np.zeros(0)
        return (round(float(np.sqrt(np.mean(x**2))), 4) if len(x) else None), len(x)

    estimates = (
        [v for r in results for v in r.estimate_heights],
        [v for r in results for v in r.estimate_errors],
    )
    fixes = ([v for r in results for v in r.heights], [v for r in results for v in r.fix_errors])
    out: list[dict[str, float | int | None]] = []
    for lo, hi in HEIGHT_BANDS_M:
        est, n = band_rmse(*estimates, lo, hi)
        fix, n_fix = band_rmse(*fixes, lo, hi)
        out.append(
            {
                "from_m": lo,
                "to_m": hi,
                "estimate_rmse_m": est,
                "fix_rmse_m": fix,
                "steps": n,
                "fixes": n_fix,
            }
        )
    return out


def figure7(results: list[RunResult], path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.5))
    for r in results:
        ax.plot(r.heights, r.fix_errors, lw=0.6, alpha=0.5)
    ax.set_xlabel("lens height above the pad (m)")
    ax.set_ylabel("per-frame marker estimate error (m)")
    ax.set_title(title)
    ax.invert_xaxis()
    ax.grid(alpha=0.3)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
