"""The detector plug: one small interface, one file per kind, chosen by config name.

A detector takes a BGR uint8 frame (any size; the camera gives 900 × 720)
and returns the H pads it sees, best first. Pixels are (col, row), 0-based
centres, in the frame given. ``center_px`` is the pad's centre (where the
H's crossbar centre is), which under a fisheye is not the centre of its box:
use it for geolocation.

``sight`` also returns a frame's *candidates* when it has no detection: boxes
the detector's first stage proposes and its later stages do not confirm. A
candidate is never a detection on its own; the lander takes one only where it
already tracks the marker (``PrecisionLander``: a pad seen from above that the
second stage stops confirming close up).
"""

from __future__ import annotations

import abc
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True, slots=True)
class Detection:
    box_px: tuple[float, float, float, float]  # x0, y0, x1, y1
    center_px: tuple[float, float]  # col, row
    score: float  # 0..1
    #: The H's outline (N, 2), frame pixels, when ``center_px`` is its area centroid: geolocation
    #: takes the centroid again on the ground plane, where a tilted view does not bias it.
    outline_px: np.ndarray | None = field(default=None, compare=False, repr=False)
    #: Which test made the detection: ``ssd`` (network and verifier), ``ssd+classical`` (the
    #: classical H test where an SSD proposal was unsure), ``classical``. The lander reports it.
    source: str = field(default="", compare=False)
    #: The SSD network's own score of the proposal the verifier scored (``score``); None for
    #: the other tests. The operating point takes a confident network as a confirmation.
    proposal_score: float | None = None


@dataclass(frozen=True, slots=True)
class Sighting:
    """One frame's detections, best first, and its candidates (none when it has detections)."""

    detections: list[Detection]
    candidates: list[Detection] = field(default_factory=list)


class Detector(abc.ABC):
    #: The config name that selects this detector (``make_detector``).
    name: str

    @abc.abstractmethod
    def detect(self, image_bgr: np.ndarray) -> list[Detection]:
        """H pads in the frame, best score first."""

    def sight(self, image_bgr: np.ndarray) -> Sighting:
        """The detections and, when there are none, the candidates (this kind proposes none)."""
        return Sighting(self.detect(image_bgr))


def check_frame(image_bgr: np.ndarray) -> None:
    """Refuse what is not a BGR uint8 frame, with a clear message."""
    if (
        not isinstance(image_bgr, np.ndarray)
        or image_bgr.dtype != np.uint8
        or image_bgr.ndim != 3
        or image_bgr.shape[2] != 3
    ):
        raise ValueError("a frame must be a BGR uint8 array of shape (height, width, 3)")
    if image_bgr.shape[0] < 16 or image_bgr.shape[1] < 16:
        raise ValueError(f"frame too small: {image_bgr.shape[1]}x{image_bgr.shape[0]}")
