"""The command-line options both trainers share (the SSD's and its verifier's)."""

from __future__ import annotations

import argparse
from pathlib import Path

from drone_agent.vision.lab.photo_frames import DEFAULT_PHOTOS
from drone_agent.vision.lab.train_data import CACHE_DIR


def has_bf16_matmul(cpuinfo: Path = Path("/proc/cpuinfo")) -> bool:
    """Whether the CPU multiplies bfloat16 natively (AMX or AVX-512 BF16).

    Without it autocast emulates bfloat16 and trains about twice as slowly as float32.
    """
    try:
        flags = set(cpuinfo.read_text().split())
    except OSError:
        return False
    return bool(flags & {"amx_bf16", "avx512_bf16"})


REPO_ROOT = Path(__file__).resolve().parents[3]


def recorded_path(path: str | Path | None) -> str | None:
    """A path as a model's record keeps it: relative to the repository where it lies inside
    it, so that the record reads the same on every checkout."""
    if path is None or path == "":
        return None
    resolved = Path(path).resolve()
    try:
        return resolved.relative_to(REPO_ROOT).as_posix()
    except ValueError:
        return str(path)


def training_parser(
    doc: str | None, frames: tuple[str, int], epochs: int, batch: int, out: Path
) -> argparse.ArgumentParser:
    """The options both trainers share (the SSD's and its verifier's)."""
    p = argparse.ArgumentParser(
        description=doc, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(f"--{frames[0]}", type=int, default=frames[1], help="rendered training frames")
    p.add_argument("--epochs", type=int, default=epochs)
    p.add_argument("--batch", type=int, default=batch)
    p.add_argument("--lr", type=float, default=3e-3)
    p.add_argument("--threads", type=int, default=2, help="torch threads")
    bf16 = p.add_mutually_exclusive_group()
    bf16.add_argument(
        "--bf16",
        dest="bf16",
        action="store_true",
        default=has_bf16_matmul(),
        help="bfloat16 autocast (the default on a CPU with bfloat16 matrix instructions)",
    )
    bf16.add_argument("--no-bf16", dest="bf16", action="store_false", help="train in float32")
    p.add_argument(
        "--photos",
        default=str(DEFAULT_PHOTOS),
        help="real photographs that pads and look-alikes are laid into (photo_frames)",
    )
    p.add_argument("--cache-dir", default=str(CACHE_DIR))
    p.add_argument("--out", default=str(out))
    return p


def parse_positive(
    p: argparse.ArgumentParser, argv: list[str] | None, *names: str
) -> argparse.Namespace:
    args = p.parse_args(argv)
    for name in names:
        if getattr(args, name) < 1:
            p.error(f"--{name.replace('_', '-')} must be at least 1")
    return args
