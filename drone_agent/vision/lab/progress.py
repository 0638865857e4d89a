"""A dependency-free progress bar for long commands (training, evaluation, benchmarks), and
the CPU a benchmark reports."""

from __future__ import annotations

import platform
import sys
import time
from pathlib import Path
from typing import TextIO


def cpu_name() -> str:
    """The CPU's model name (Linux), else what ``platform`` says."""
    info = Path("/proc/cpuinfo")
    if info.exists():
        for line in info.read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor() or platform.machine()


class Progress:
    """``with Progress(total, "label") as bar: bar.update(n, loss=0.3)`` draws on stderr."""

    def __init__(
        self, total: int, label: str, stream: TextIO = sys.stderr, width: int = 30
    ) -> None:
        self.total = max(1, total)
        self.label = label
        self.stream = stream
        self.width = width
        self.done = 0
        self._start = time.monotonic()
        self._last_draw = 0.0
        self._extra = ""

    def __enter__(self) -> Progress:
        self._draw("")
        return self

    def __exit__(self, *exc: object) -> None:
        self._draw(self._extra, force=True)
        self.stream.write("\n")
        self.stream.flush()

    def update(self, n: int = 1, **figures: float) -> None:
        self.done = min(self.total, self.done + n)
        self._extra = " ".join(f"{k}={v:.4g}" for k, v in figures.items())
        self._draw(self._extra)

    def _draw(self, extra: str, force: bool = False) -> None:
        now = time.monotonic()
        if not force and now - self._last_draw < 0.5 and self.done < self.total:
            return
        self._last_draw = now
        frac = self.done / self.total
        elapsed = now - self._start
        eta = elapsed / frac - elapsed if frac > 0 else 0.0
        bar = "#" * int(frac * self.width) + "-" * (self.width - int(frac * self.width))
        self.stream.write(
            f"\r{self.label} [{bar}] {self.done}/{self.total} {elapsed / 60:5.1f} min, eta {eta / 60:5.1f} min {extra}  "
        )
        self.stream.flush()
