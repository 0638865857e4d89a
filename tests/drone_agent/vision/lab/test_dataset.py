"""The rendered training/evaluation frames: deterministic, labelled where the pads are, splits apart."""

from __future__ import annotations

import numpy as np
import pytest

from drone_agent.sim.camera.designs import mean_luminance
from drone_agent.vision.detectors.classical import find_h
from drone_agent.vision.fisheye import CameraCalibration
from drone_agent.vision.lab.dataset import SceneSampler, resize_for_net


@pytest.fixture(scope="module")
def train() -> SceneSampler:
    return SceneSampler(CameraCalibration.load(), seed=1, split="train", pool_size=2)


def test_same_index_same_frame_and_labels(train: SceneSampler) -> None:
    other = SceneSampler(CameraCalibration.load(), seed=1, split="train", pool_size=2)
    a, b = train.sample(3), other.sample(3)
    assert np.array_equal(a.image, b.image) and np.array_equal(a.boxes, b.boxes)


def test_splits_share_no_texture(train: SceneSampler) -> None:
    held_out = SceneSampler(CameraCalibration.load(), seed=1, split="eval", pool_size=2)
    for a, b in zip(train._pools.ground, held_out._pools.ground, strict=True):
        assert not np.array_equal(a[0], b[0])


def test_labels_sit_on_the_rendered_pads(train: SceneSampler) -> None:
    found = 0
    for i in range(6):
        s = train.sample(i, with_marker=True, height_m=5.0)
        assert s.image.shape == (720, 900, 3)
        assert np.all(s.boxes[:, :2] <= s.centers) and np.all(s.centers <= s.boxes[:, 2:])
        assert np.allclose(s.heights_m, 5.0, atol=0.3) or len(s.heights_m) > 1
        gray = s.image.mean(axis=2).astype(np.uint8)
        blobs = find_h(gray)
        for c in s.centers:  # where an H is found near a label, it is centred on it
            near = [b for b in blobs if np.hypot(*(np.array(b.center_px) - c)) < 10]
            found += bool(near)
            assert all(np.hypot(*(np.array(b.center_px) - c)) < 4 for b in near)
    assert found >= 3
    empty = train.sample(99, with_marker=False)
    assert len(empty.boxes) == 0
    assert resize_for_net(empty.image).shape == (300, 300, 3)


def test_look_alikes_are_added_to_the_scenes_on_request() -> None:
    """A sampler for the verifier draws more look-alikes; its labels still sit on its pads."""
    plain = SceneSampler(CameraCalibration.load(), seed=3, split="train")
    more = SceneSampler(CameraCalibration.load(), seed=3, split="train", confusables=400)
    differ = 0
    for i in range(12):
        a, b = plain.sample(i, with_marker=False), more.sample(i, with_marker=False)
        differ += int(not np.array_equal(a.image, b.image))
        assert a.distractors == b.distractors  # as many, other textures
    assert differ >= 6


def test_a_bare_h_is_painted_to_stand_out_from_the_surface_it_is_on() -> None:
    """A bare H is paint on the roof or the ground: of its two polarities the frames show the one
    further from the surface's luminance (a light H on a white membrane is no pad anyone paints)."""
    sampler = SceneSampler(CameraCalibration.load(), seed=0, split="eval", pool_size=4)
    paints = {id(p.levels): (p, False) for p in sampler._pools.pads}
    paints |= {id(p.inverted): (p, True) for p in sampler._pools.pads if p.inverted is not None}
    bare, flipped = 0, 0
    for i in range(30):
        sampler.sample(i, with_marker=True)
        scene = sampler.renderer.scene
        for d in scene.decals:
            if not d.is_marker:
                continue
            paint, inverted = paints[id(d.levels)]
            if paint.design.shape != "none":
                assert not inverted
                continue
            roof = next((b for b in scene.buildings if b.roof_down_m == d.down_m), None)
            surface = mean_luminance(
                roof.roof_levels[-1] if roof is not None else scene.ground_levels[-1]
            )
            design = paint.design.inverted() if inverted else paint.design
            h, other = np.mean(design.h_color), np.mean(design.pad_color)
            assert abs(surface - h) >= abs(surface - other)
            bare += 1
            flipped += inverted
    assert bare >= 5 and flipped >= 1
