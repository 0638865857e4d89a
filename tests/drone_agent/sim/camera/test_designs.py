"""Pad designs: names parse, textures have the right coverage, distractors are not H pads."""

from __future__ import annotations

import numpy as np
import pytest

from drone_agent.sim.camera.designs import (
    CONFUSABLE_KINDS,
    DISTRACTOR_KINDS,
    MarkerDesign,
    distractor_texture,
    marker_texture,
)


@pytest.mark.parametrize(
    ("name", "corner_opaque", "centre_light"),
    [
        ("h_square", True, True),
        ("h_square_inverse_border", True, False),
        ("h_circle_deco", False, True),
        ("h_bare", False, True),
        ("h_polygon", False, True),
    ],
)
def test_named_designs(name: str, corner_opaque: bool, centre_light: bool) -> None:
    tex = marker_texture(MarkerDesign.named(name), 256)
    assert tex.shape == (256, 256, 4)
    assert bool(tex[2, 2, 3] > 200) is corner_opaque
    centre = tex[128, 128]
    assert centre[3] == 255  # the crossbar's middle is paint in every design
    assert bool(centre[:3].mean() > 128) is centre_light


@pytest.mark.parametrize("bad", ["square", "h_triangle", "h_square_glow", "x_square"])
def test_unknown_design_names_are_refused(bad: str) -> None:
    with pytest.raises(ValueError, match="unknown marker design"):
        MarkerDesign.named(bad)


def test_random_designs_and_distractors_vary() -> None:
    rng = np.random.default_rng(0)
    designs = {MarkerDesign.random(rng).shape for _ in range(40)}
    assert designs == {"none", "square", "circle", "polygon"}
    for kind in DISTRACTOR_KINDS:
        tex = distractor_texture(kind, rng, 128)
        assert tex.shape == (128, 128, 4) and tex[..., 3].max() == 255, kind
    with pytest.raises(ValueError):
        distractor_texture("h", rng)


def test_look_alike_letters_are_drawn_from_the_set_asked_for() -> None:
    """The verifier's extra look-alikes: the same draw with another letter is another glyph."""

    def glyph(letter: str, seed: int) -> np.ndarray:  # BGRA; on a plate half the time
        rng = np.random.default_rng(seed)
        return distractor_texture("letter", rng, 128, letters=letter)

    for seed in range(6):
        m, n = glyph("M", seed), glyph("N", seed)
        assert np.abs(m.astype(int) - n.astype(int)).max() > 100  # strokes where the other has none
    assert set(CONFUSABLE_KINDS) <= set(DISTRACTOR_KINDS)
