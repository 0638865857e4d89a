"""Training frames from real photographs: pads and look-alikes laid into them.

The renders teach the detector what an H pad is; they also teach it what our renderer's
grounds look like, and a detector trained on them alone does not trust a pad in a real
photo (``realset/PROVENANCE.md``). These frames put the pads on real floors, benches, lawns
and clutter under each photo's own measured light, colour cast, noise and blur
(:func:`~drone_agent.vision.lab.realset.compose.lay_in`), seen by a pinhole camera from
near its axis to 60° off it, far and near, with the renderer's own look-alikes (letters,
ladders, bars, crosses, grids) laid in the same way as negatives, and the photos themselves
as frames without a pad. The photos are ``backgrounds/`` (``PROVENANCE.md`` there), never
the validation sets' photos.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import cv2
import numpy as np

from drone_agent.sim.camera.designs import (
    CONFUSABLE_KINDS,
    DISTRACTOR_KINDS,
    MarkerDesign,
    distractor_texture,
    marker_texture,
)
from drone_agent.vision.lab.dataset import Sample
from drone_agent.vision.lab.realset.compose import SHEET_PX, Pose, draw_pad, lay_in

BACKGROUNDS_DIR = Path(__file__).resolve().parent / "backgrounds"
DEFAULT_PHOTOS = BACKGROUNDS_DIR / "px4_train"
PAD_POSE = Pose(tilt_deg=(0.0, 60.0), extent=(0.06, 0.6))
LOOKALIKE_POSE = Pose(tilt_deg=(0.0, 60.0), extent=(0.05, 0.35))
_PADS_IN_FRAME = (0, 1, 2)
_PADS_P = (0.3, 0.6, 0.1)


def photo_paths(folder: Path) -> list[Path]:
    paths = sorted(p for p in folder.iterdir() if p.suffix.lower() in (".jpg", ".jpeg", ".png"))
    if not paths:
        raise ValueError(f"no photos in {folder}")
    return paths


def photo_set_key(folder: Path) -> str:
    """Names the photo set in cache file names: another set of photos makes other frames."""
    names = "\n".join(p.name for p in photo_paths(folder))
    return f"photos{hashlib.sha256(names.encode()).hexdigest()[:8]}"


class PhotoScenes:
    """Frame ``i`` of a seed: a view cut from one of the photos, with 0–2 pads laid in."""

    def __init__(self, folder: Path, seed: int) -> None:
        self.paths = photo_paths(folder)
        self.seed = seed
        self._photos: dict[int, np.ndarray] = {}

    def _photo(self, k: int) -> np.ndarray:
        if k not in self._photos:
            image = cv2.imread(str(self.paths[k]), cv2.IMREAD_COLOR)
            if image is None:
                raise ValueError(f"cannot read {self.paths[k]}")
            self._photos[k] = image
        return self._photos[k]

    def sample(self, i: int) -> Sample:
        rng = np.random.default_rng([self.seed, 7, i])
        image = _view(self._photo(int(rng.integers(len(self.paths)))), rng)
        for _ in range(int(rng.choice(3, p=(0.5, 0.35, 0.15)))):
            image, _ = lay_in(image, _lookalike(rng), rng, LOOKALIKE_POSE)
        boxes: list[np.ndarray] = []
        centers: list[np.ndarray] = []
        for _ in range(int(rng.choice(_PADS_IN_FRAME, p=_PADS_P))):
            laid, corners = lay_in(image, _pad(rng), rng, PAD_POSE)
            box = np.concatenate([corners.min(axis=0), corners.max(axis=0)])
            if any(_overlap(box, b) for b in boxes):
                continue  # a pad under another is not a pad a label could name
            image = laid
            boxes.append(box)
            centers.append(_diagonals_meet(corners))
        ok, jpeg = cv2.imencode(
            ".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, int(rng.integers(50, 95))]
        )
        decoded = cv2.imdecode(jpeg, cv2.IMREAD_COLOR) if ok else None
        if decoded is not None:
            image = decoded
        n = len(boxes)
        return Sample(
            image=image,
            boxes=np.array(boxes, np.float64).reshape(n, 4),
            centers=np.array(centers, np.float64).reshape(n, 2),
            heights_m=np.zeros(n),
            ignore=np.zeros((0, 4)),
        )


def _view(photo: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A crop of a third to all of the photo, turned and mirrored, 320–800 px on its long side,
    with the exposure and white balance of another camera."""
    h, w = photo.shape[:2]
    frac = rng.uniform(0.55, 1.0)
    cw, ch = int(w * frac), int(h * frac * rng.uniform(0.8, 1.25))
    ch = min(ch, h)
    x0, y0 = int(rng.integers(0, w - cw + 1)), int(rng.integers(0, h - ch + 1))
    view = photo[y0 : y0 + ch, x0 : x0 + cw]
    if rng.random() < 0.5:
        view = view[:, ::-1]
    view = np.rot90(view, int(rng.integers(4)))
    long_side = rng.uniform(320, 800)
    s = long_side / max(view.shape[:2])
    size = (max(32, round(view.shape[1] * s)), max(32, round(view.shape[0] * s)))
    view = cv2.resize(np.ascontiguousarray(view), size, interpolation=cv2.INTER_AREA)
    gain = rng.uniform(0.7, 1.3) * rng.uniform(0.9, 1.1, 3)
    gamma = rng.uniform(0.8, 1.25)
    out = 255.0 * (view.astype(np.float32) / 255.0) ** gamma * gain.astype(np.float32)
    return np.clip(out, 0, 255).astype(np.uint8)


def _pad(rng: np.random.Generator) -> np.ndarray:
    """A pad as printed or painted: a sheet of the proxy's designs or one of the renderer's."""
    if rng.random() < 0.5:
        return draw_pad(rng)
    return marker_texture(MarkerDesign.random(rng), SHEET_PX, 1)


def _lookalike(rng: np.random.Generator) -> np.ndarray:
    kinds = CONFUSABLE_KINDS if rng.random() < 0.5 else DISTRACTOR_KINDS
    return distractor_texture(str(rng.choice(kinds)), rng, SHEET_PX, 1)


def _overlap(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3])


def _diagonals_meet(corners: np.ndarray) -> np.ndarray:
    """The sheet's centre in the photo: where its diagonals cross (perspective keeps it)."""
    p0, p1, p2, p3 = (c.astype(np.float64) for c in corners)
    d1, d2 = p2 - p0, p3 - p1
    t = np.linalg.solve(np.column_stack([d1, -d2]), p1 - p0)[0]
    return p0 + t * d1
