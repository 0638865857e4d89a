"""Training frames from real photographs, and the validation proxy they must not change."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest

from drone_agent.vision.lab.photo_frames import (
    DEFAULT_PHOTOS,
    PhotoScenes,
    photo_paths,
    photo_set_key,
)
from drone_agent.vision.lab.realset import compose

REALSET = Path(compose.__file__).resolve().parent


def test_a_photo_frame_is_reproducible_and_its_pads_lie_inside_it() -> None:
    scenes = PhotoScenes(DEFAULT_PHOTOS, seed=0)
    counts = []
    for i in range(12):
        s = scenes.sample(i)
        again = PhotoScenes(DEFAULT_PHOTOS, seed=0).sample(i)
        assert np.array_equal(s.image, again.image) and np.array_equal(s.boxes, again.boxes)
        h, w = s.image.shape[:2]
        assert 320 <= max(h, w) <= 800
        counts.append(len(s.boxes))
        for (x0, y0, x1, y1), (cx, cy) in zip(s.boxes, s.centers, strict=True):
            assert 0 <= x0 < cx < x1 <= w and 0 <= y0 < cy < y1 <= h
    # Frames without a pad teach what is not one; some frames hold two.
    assert 0 in counts and max(counts) >= 1
    assert not np.array_equal(
        scenes.sample(0).image, PhotoScenes(DEFAULT_PHOTOS, 1).sample(0).image
    )


def test_a_laid_in_pad_is_printed_where_its_corners_say() -> None:
    photo = np.full((480, 640, 3), 128, np.uint8)
    sheet = np.zeros((compose.SHEET_PX, compose.SHEET_PX, 3), np.uint8)
    sheet[:, : compose.SHEET_PX // 2] = 255  # the sheet's left half white
    rng = np.random.default_rng(3)
    image, corners = compose.lay_in(photo, sheet, rng, compose.Pose(tilt_deg=(40.0, 40.0)))
    # The white half lies between corners 0 and 3 (the sheet's left edge) and the middle.
    left = (corners[0] + corners[3]) / 2
    right = (corners[1] + corners[2]) / 2
    at = lambda p: float(image[int(p[1]), int(p[0])].mean())  # noqa: E731
    assert at(left * 0.8 + right * 0.2) > at(left * 0.2 + right * 0.8) + 40


def test_the_centre_of_a_sheet_seen_in_perspective_is_where_its_diagonals_meet() -> None:
    from drone_agent.vision.lab.photo_frames import _diagonals_meet

    s = 400.0
    square = np.array([[0, 0], [s, 0], [s, s], [0, s]], np.float32)
    seen = np.array([[100, 80], [420, 120], [380, 400], [60, 300]], np.float32)
    hom = cv2.getPerspectiveTransform(square, seen)
    centre = cv2.perspectiveTransform(np.array([[[s / 2, s / 2]]], np.float32), hom)[0, 0]
    assert math.dist(_diagonals_meet(seen), centre) < 1e-3
    # The box's middle is not it: the far half of a tilted sheet is smaller.
    box_middle = (seen.min(axis=0) + seen.max(axis=0)) / 2
    assert math.dist(box_middle, centre) > 5


def test_the_validation_proxy_is_still_the_one_its_seed_makes(tmp_path: Path) -> None:
    """Training shares the proxy's compositing code: the committed proxy frames must come out
    of it unchanged, or its figures stop comparing with earlier ones."""
    photos = tmp_path / "photos"
    photos.mkdir()
    for p in photo_paths(REALSET / "px4_photos"):
        shutil.copy(p, photos / p.name)
    compose.build(photos, tmp_path / "out", seed=0)
    committed = REALSET / "px4_pads" / "labels"
    made = sorted((tmp_path / "out" / "labels").glob("pad_*.txt"))
    assert len(made) == len(list(committed.glob("pad_*.txt"))) == 120
    for label in made:
        assert label.read_text() == (committed / label.name).read_text(), label.name


def test_the_training_photos_are_none_of_the_validation_photos() -> None:
    training = {p.read_bytes() for p in photo_paths(DEFAULT_PHOTOS)}
    names = {p.name for p in photo_paths(DEFAULT_PHOTOS)}
    for p in photo_paths(REALSET / "px4_photos"):
        assert p.name not in names and p.read_bytes() not in training


def test_an_empty_photo_folder_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="no photos"):
        PhotoScenes(tmp_path, 0)


def test_the_photo_set_key_changes_with_the_set_of_photos(tmp_path: Path) -> None:
    """Cached frames are named by the set: one photo more or less must not reuse the cache."""
    some = tmp_path / "some"
    some.mkdir()
    for src in photo_paths(DEFAULT_PHOTOS)[:3]:
        shutil.copy(src, some / src.name)
    key = photo_set_key(some)
    assert key.startswith("photos") and key == photo_set_key(some)
    assert key != photo_set_key(DEFAULT_PHOTOS)
    (some / photo_paths(some)[0].name).unlink()
    assert photo_set_key(some) != key
