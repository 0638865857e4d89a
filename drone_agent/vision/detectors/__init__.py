"""H-pad detectors behind one interface, chosen by config name: ``ssd`` or ``classical``."""

from __future__ import annotations

import argparse
from typing import Any

from drone_agent.vision.detectors.base import Detection, Detector, Sighting

DETECTOR_NAMES = ("ssd", "classical")


def make_detector(name: str, **options: Any) -> Detector:
    """The detector a config names; options go to its constructor (e.g. ``threads=1``)."""
    if name == "ssd":
        from drone_agent.vision.detectors.ssd import SsdDetector  # onnxruntime loads only when used

        return SsdDetector(**options)
    if name == "classical":
        from drone_agent.vision.detectors.classical import ClassicalDetector

        return ClassicalDetector(**options)
    raise ValueError(f"unknown detector {name!r}: choose one of {', '.join(DETECTOR_NAMES)}")


def add_ssd_model_options(p: argparse.ArgumentParser, *, allow_no_verifier: bool = True) -> None:
    """``--model`` and ``--verifier``: the commands that score the SSD also score a candidate."""
    p.add_argument("--model", help="ONNX model for the SSD (default: the committed one)")
    p.add_argument(
        "--verifier",
        help="ONNX model of the SSD's second stage"
        + (", or 'none' for the network's own scores" if allow_no_verifier else "")
        + " (default: the committed one)",
    )


def ssd_model_options(args: argparse.Namespace) -> dict[str, Any]:
    """The ``SsdDetector`` options those two flags ask for (none: the committed models)."""
    options: dict[str, Any] = {}
    if args.model:
        options["model_path"] = args.model
    if args.verifier:
        options["verifier_path"] = None if args.verifier == "none" else args.verifier
    return options


__all__ = [
    "DETECTOR_NAMES",
    "Detection",
    "Detector",
    "Sighting",
    "add_ssd_model_options",
    "make_detector",
    "ssd_model_options",
]
