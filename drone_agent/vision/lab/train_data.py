"""The SSD's training frames: rendered once, cached as JPEG chunks, augmented per epoch.

``build_dataset`` renders (or loads) labelled frames of :class:`SceneSampler` at the
network's input size under ``data/vision/``; :class:`RenderedFrames` decodes one,
augments it (flips, motion blur, brightness, as the paper did) and matches its pads to
the anchors.
"""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import torch

from drone_agent.sim.camera.effects import line_kernel
from drone_agent.vision.anchors import anchors_as_corners, iou_matrix, match
from drone_agent.vision.fisheye import CameraCalibration
from drone_agent.vision.lab.dataset import RENDER_VERSION, SceneSampler, resize_for_net
from drone_agent.vision.lab.photo_frames import PhotoScenes, photo_set_key
from drone_agent.vision.lab.progress import Progress

CACHE_DIR = Path("data") / "vision"


CHUNK = 2000


def build_dataset(
    seeds: list[int],
    samples: int,
    size: int,
    cache_dir: Path,
    photos: Path | None = None,
    photo_samples: int = 0,
) -> dict[str, np.ndarray]:
    """Render (or load from the cache) ``samples`` training frames of each seed at network size,
    JPEG-encoded, and ``photo_samples`` frames of real ``photos`` with pads laid in
    (:class:`~drone_agent.vision.lab.photo_frames.PhotoScenes`, the first seed).

    Frames are cached in chunks of ``CHUNK`` (sample ``i`` of a seed never changes),
    so asking for more samples renders only the new chunks.
    """
    chunks = [
        _chunk(seed, k, min(CHUNK, samples - k * CHUNK), size, cache_dir)
        for seed in seeds
        for k in range(math.ceil(samples / CHUNK))
    ]
    if photos is not None and photo_samples:
        chunks += [
            _chunk(seeds[0], k, min(CHUNK, photo_samples - k * CHUNK), size, cache_dir, photos)
            for k in range(math.ceil(photo_samples / CHUNK))
        ]
    out: dict[str, np.ndarray] = {}
    for key in ("jpeg", "boxes", "centers", "ignore"):
        out[key] = np.concatenate([c[key] for c in chunks])
    for end, key in (("jpeg_end", "jpeg"), ("box_end", "boxes"), ("ignore_end", "ignore")):
        offsets = np.cumsum([0] + [len(c[key]) for c in chunks[:-1]])
        out[end] = np.concatenate([c[end] + off for c, off in zip(chunks, offsets, strict=True)])
    return out


def _chunk(
    seed: int, k: int, n: int, size: int, cache_dir: Path, photos: Path | None = None
) -> dict[str, np.ndarray]:
    if photos is None:
        name = f"train-r{RENDER_VERSION}-seed{seed}-chunk{k}-n{n}-s{size}.npz"
    else:
        name = f"{photo_set_key(photos)}-seed{seed}-chunk{k}-n{n}-s{size}.npz"
    path = cache_dir / name
    if path.exists():
        with np.load(path) as z:
            return {key: z[key] for key in z.files}
    sampler: SceneSampler | PhotoScenes = (
        SceneSampler(CameraCalibration.load(), seed=seed, split="train")
        if photos is None
        else PhotoScenes(photos, seed)
    )
    jpegs, boxes, centers, ignores = [], [], [], []
    with Progress(n, f"{'render' if photos is None else 'photo'} chunk {k}") as bar:
        for i in range(k * CHUNK, k * CHUNK + n):
            s = sampler.sample(i)
            sx, sy = size / s.image.shape[1], size / s.image.shape[0]
            scale4 = np.array([sx, sy, sx, sy], np.float32)
            ok, buf = cv2.imencode(
                ".jpg", resize_for_net(s.image, size), [cv2.IMWRITE_JPEG_QUALITY, 95]
            )
            assert ok
            jpegs.append(buf.tobytes())
            boxes.append(s.boxes * scale4 / size)
            centers.append(s.centers * scale4[:2] / size)
            ignores.append(s.ignore * scale4 / size)
            bar.update()
    data = {
        "jpeg": np.frombuffer(b"".join(jpegs), np.uint8),
        "jpeg_end": np.cumsum([len(j) for j in jpegs]),
        "box_end": np.cumsum([len(b) for b in boxes]),
        "boxes": np.concatenate(boxes).reshape(-1, 4),
        "centers": np.concatenate(centers).reshape(-1, 2),
        "ignore_end": np.cumsum([len(b) for b in ignores]),
        "ignore": np.concatenate(ignores).reshape(-1, 4),
    }
    cache_dir.mkdir(parents=True, exist_ok=True)
    np.savez(path, allow_pickle=True, **data)
    return data


class RenderedFrames(
    torch.utils.data.Dataset[tuple[torch.Tensor, torch.Tensor, torch.Tensor, int]]
):
    def __init__(
        self, data: dict[str, np.ndarray], anchors: np.ndarray, seed: int, min_positives: int
    ) -> None:
        self.d = data
        self.anchors = anchors
        self.seed = seed
        self.min_positives = min_positives
        self.epoch = 0

    def __len__(self) -> int:
        return len(self.d["jpeg_end"])

    def _slice(self, key: str, ends: str, i: int) -> np.ndarray:
        e = self.d[ends]
        return self.d[key][(e[i - 1] if i else 0) : e[i]]

    def __getitem__(self, i: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, int]:
        rng = np.random.default_rng([self.seed, self.epoch, i])
        img = cv2.imdecode(self._slice("jpeg", "jpeg_end", i), cv2.IMREAD_COLOR)
        assert img is not None
        boxes = self._slice("boxes", "box_end", i).copy()
        centers = self._slice("centers", "box_end", i).copy()
        ignore = self._slice("ignore", "ignore_end", i).copy()
        img, boxes, centers, ignore = augment(rng, img, boxes, centers, ignore)
        labels, targets = match(self.anchors, boxes, centers, min_positives=self.min_positives)
        if len(ignore):
            near = iou_matrix(anchors_as_corners(self.anchors), ignore).max(axis=1) >= 0.3
            labels[near & (labels != 1)] = -1
        x = torch.from_numpy(np.ascontiguousarray(img.transpose(2, 0, 1))).float().div_(255.0)
        return x, torch.from_numpy(labels), torch.from_numpy(targets), i


def augment(
    rng: np.random.Generator,
    img: np.ndarray,
    boxes: np.ndarray,
    centers: np.ndarray,
    ignore: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Flips, and blurred / brightness-changed copies of the frame."""
    if rng.random() < 0.5:
        img = img[:, ::-1]
        boxes[:, [0, 2]] = 1.0 - boxes[:, [2, 0]]
        ignore[:, [0, 2]] = 1.0 - ignore[:, [2, 0]]
        centers[:, 0] = 1.0 - centers[:, 0]
    if rng.random() < 0.5:
        img = img[::-1]
        boxes[:, [1, 3]] = 1.0 - boxes[:, [3, 1]]
        ignore[:, [1, 3]] = 1.0 - ignore[:, [3, 1]]
        centers[:, 1] = 1.0 - centers[:, 1]
    img = np.ascontiguousarray(img)
    if rng.random() < 0.25:
        img = cv2.filter2D(
            img, -1, line_kernel(float(rng.uniform(1.0, 3.0)), float(rng.uniform(0, math.pi)))
        )
    if rng.random() < 0.3:
        img = cv2.convertScaleAbs(
            img, alpha=float(rng.uniform(0.5, 1.7)), beta=float(rng.uniform(-20, 20))
        )
    return img, boxes, centers, ignore
