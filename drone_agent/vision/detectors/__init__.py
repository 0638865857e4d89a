"""H-pad detectors behind one interface, chosen by config name: ``ssd`` or ``classical``."""

from __future__ import annotations

from typing import Any

from drone_agent.vision.detectors.base import Detection, Detector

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


__all__ = ["DETECTOR_NAMES", "Detection", "Detector", "make_detector"]
