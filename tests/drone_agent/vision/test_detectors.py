"""Both detectors on rendered frames, the committed SSD model, and the no-torch-at-runtime rule."""

from __future__ import annotations

import math
import subprocess
import sys

import cv2
import numpy as np
import pytest

from drone_agent.sim.camera import CameraEffects, CameraRenderer, MarkerProjection
from drone_agent.sim.world import World
from drone_agent.vision.anchors import iou_matrix
from drone_agent.vision.detectors import make_detector
from drone_agent.vision.detectors.classical import H_TEMPLATE_OUTLINE, find_h
from drone_agent.vision.detectors.h_in_box import (
    REFINE_MAX_SIDE_PX,
    classical_h_near,
    refine_center,
)
from drone_agent.vision.detectors.ssd import (
    CANDIDATE_SCORE,
    DEFAULT_MODEL_PATH,
    MAX_CANDIDATES,
    SsdDetector,
)
from drone_agent.vision.fisheye import CameraCalibration, rotation_from_rpy
from tests.support.narrow import known

from .conftest import marker_down

VIEWS = [  # height above the pad, offset north/east, roll/pitch/yaw degrees
    (2.5, 0.3, -0.2, (0, 0, 10)),
    (5.0, -2.0, 2.5, (5, -3, 60)),
    (9.0, 4.0, -5.0, (-8, 6, -120)),
    (14.0, 6.0, 7.0, (10, 10, 170)),
]


def _view(
    renderer: CameraRenderer,
    world: World,
    h: float,
    dn: float,
    de: float,
    rpy: tuple[float, float, float],
) -> tuple[np.ndarray, MarkerProjection]:
    m = world.marker("destination")
    pos = np.array([m.north_m + dn, m.east_m + de, marker_down(world) - h])
    R = rotation_from_rpy(*(math.radians(a) for a in rpy))  # noqa: N806
    return renderer.render(pos, R, 1.0), renderer.project_marker("destination", pos, R)


@pytest.fixture(scope="module")
def ssd() -> SsdDetector:
    return SsdDetector(threads=1, lens=CameraCalibration.load().model)


NOISY = CameraEffects(motion_blur_px=1.5, brightness=0.8, noise_std=3.0, jpeg_quality=80)


@pytest.fixture(scope="module")
def noisy_renderer(renderer: CameraRenderer) -> CameraRenderer:
    """The default world with the camera's blur, exposure change and noise, and stream compression."""
    return CameraRenderer(renderer.calibration, renderer.scene, effects=NOISY, seed=4)


@pytest.mark.parametrize("view", VIEWS)
def test_ssd_finds_the_pad_and_its_centre(
    ssd: SsdDetector, renderer: CameraRenderer, world: World, view: tuple
) -> None:
    """Found in every one of five noise draws; the centre within 2 px at the median.

    When the H's outline is lost in a draw's noise (about 1 in 30 at 14 m), the centre is
    the network's regression, a few pixels off: hence the median, and 6 px at worst.
    """
    errors = []
    for seed in range(5):
        noisy = CameraRenderer(renderer.calibration, renderer.scene, effects=NOISY, seed=seed)
        image, proj = _view(noisy, world, *view)
        detections = ssd.detect(image)
        assert detections, f"the pad was not detected (noise draw {seed})"
        best = detections[0]
        assert iou_matrix(np.array([best.box_px]), np.array([proj.bbox_px]))[0, 0] > 0.5
        assert ssd.score_threshold <= best.score <= 1.0
        errors.append(math.dist(best.center_px, known(proj.center_px)))
    assert float(np.median(errors)) < 2.0 and max(errors) < 6.0, errors


def test_a_close_pads_centre_is_the_h_fit_on_its_shrunk_crop(
    ssd: SsdDetector, renderer: CameraRenderer, world: World
) -> None:
    """1.5 m over the pad (the last metres of a landing): the box is far wider than the crop the
    H fit runs on, and the centre is still the fit's, within a pixel of the pad's."""
    errors = []
    for seed in range(3):
        noisy = CameraRenderer(renderer.calibration, renderer.scene, effects=NOISY, seed=seed)
        image, proj = _view(noisy, world, 1.5, 0.0, 0.0, (0, 0, 45))
        detection, *_ = ssd.verified(image)
        x0, y0, x1, y1 = detection.box_px
        assert max(x1 - x0, y1 - y0) > 3 * REFINE_MAX_SIDE_PX
        assert detection.outline_px is not None  # the centre is the H fit's
        errors.append(math.dist(detection.center_px, known(proj.center_px)))
    assert max(errors) < 1.0, errors


def test_ssd_sees_no_pad_on_open_ground(
    ssd: SsdDetector, noisy_renderer: CameraRenderer, world: World
) -> None:
    m = world.marker("destination")
    b = world.buildings[0]
    pos = np.array(
        [b.north_m + 40.0, b.east_m - 30.0, marker_down(world) - 6.0]
    )  # open ground, no pad in view
    assert not noisy_renderer.project_marker("destination", pos, np.eye(3)).visible
    assert ssd.detect(noisy_renderer.render(pos, np.eye(3))) == []
    assert m.design == "h_square"


def test_a_frame_with_detections_has_no_candidates(
    ssd: SsdDetector, renderer: CameraRenderer, world: World
) -> None:
    image, _ = _view(renderer, world, *VIEWS[1])
    sighting = ssd.sight(image)
    assert sighting.detections == ssd.detect(image) != [] and sighting.candidates == []


def test_a_pad_the_second_stage_does_not_confirm_is_a_candidate(
    renderer: CameraRenderer, world: World
) -> None:
    """With a threshold nothing reaches, the network's box on the pad comes back as a candidate
    (without the classical second opinion, which confirms this clean H at 1.0)."""
    strict = SsdDetector(
        threads=1,
        lens=CameraCalibration.load().model,
        score_threshold=0.99999,
        second_opinion=False,
    )
    image, proj = _view(renderer, world, *VIEWS[1])
    sighting = strict.sight(image)
    assert sighting.detections == [] and 1 <= len(sighting.candidates) <= MAX_CANDIDATES
    best = sighting.candidates[0]
    assert iou_matrix(np.array([best.box_px]), np.array([proj.bbox_px]))[0, 0] > 0.5
    assert CANDIDATE_SCORE <= best.score < 1.0  # the network's own score, not the verifier's
    assert math.dist(best.center_px, known(proj.center_px)) < 15.0  # the network's own centre


def test_the_classical_detector_has_no_candidates(renderer: CameraRenderer, world: World) -> None:
    image, _ = _view(renderer, world, *VIEWS[1])
    classical = make_detector("classical", lens=CameraCalibration.load().model)
    assert classical.sight(image).candidates == []


@pytest.mark.parametrize("view", VIEWS[:3])
def test_classical_finds_a_clean_pad(renderer: CameraRenderer, world: World, view: tuple) -> None:
    image, proj = _view(renderer, world, *view)
    detections = make_detector("classical", lens=renderer.calibration.model).detect(image)
    assert detections
    assert min(math.dist(d.center_px, known(proj.center_px)) for d in detections) < 2.0


def _drawn(outline: np.ndarray, transform: np.ndarray) -> np.ndarray:
    """A light shape on a dark 300 x 300 frame, its outline mapped by a 2 x 2 matrix about (150, 150)."""
    img = np.full((300, 300), 40, np.uint8)
    pts = (outline - outline.mean(axis=0)) @ transform.T + 150.0
    cv2.fillPoly(img, [np.round(pts).astype(np.int32)], 230)
    return img


H_OUTLINE = H_TEMPLATE_OUTLINE.reshape(-1, 2).astype(np.float64)  # 42 x 60 units


@pytest.mark.parametrize(
    "transform",
    [
        np.array([[2.0, 1.2], [0.0, 2.0]]),  # sheared: a pad off the image centre, seen obliquely
        np.array([[2.4, 0.8], [0.3, 1.0]]),  # foreshortened to less than half its height
        np.array([[2.5, 1.8], [0.2, 1.6]]),
    ],
)
def test_the_h_test_finds_an_h_seen_obliquely(transform: np.ndarray) -> None:
    blobs = find_h(_drawn(H_OUTLINE, transform), oblique=True)
    assert blobs and blobs[0].score >= 0.9
    assert math.dist(blobs[0].center_px, (150, 150)) < 1.5
    upright = transform @ np.array([0.0, 60.0])  # the uprights' true length in the frame
    assert blobs[0].height_px == pytest.approx(float(np.hypot(*upright)), rel=0.1)


def test_the_h_search_can_be_held_to_a_circle_round_a_guess() -> None:
    image = _drawn(H_OUTLINE, np.array([[2.0, 1.2], [0.0, 2.0]]))  # centred on (150, 150)
    assert find_h(image, oblique=True, near=(160.0, 145.0, 20.0))
    assert find_h(image, oblique=True, near=(60.0, 150.0, 60.0)) == []


def test_one_threshold_over_a_pads_crop_finds_an_h_too_faint_for_the_local_one() -> None:
    # A printed sheet in dim light: its H 9 grey levels off the sheet, under the local-mean
    # threshold's 15, the sheet darker than the floor round it (a pad's crop, as the SSD cuts it).
    img = np.full((300, 300), 120, np.uint8)
    cv2.rectangle(img, (40, 40), (260, 260), 90, -1)
    pts = (H_OUTLINE - H_OUTLINE.mean(axis=0)) * 2.0 + 150.0
    cv2.fillPoly(img, [np.round(pts).astype(np.int32)], 99)
    assert find_h(img, oblique=True) == []
    blobs = find_h(img, oblique=True, segmentation="global")
    assert blobs and blobs[0].score >= 0.9
    assert math.dist(blobs[0].center_px, (150, 150)) < 1.5


@pytest.mark.parametrize(("h_px", "refined"), [(60.0, True), (46.0, True), (30.0, False)])
def test_an_h_small_in_its_box_refines_it_down_to_a_sheet_turned_45_degrees(
    h_px: float, refined: bool
) -> None:
    # A 200 px box: the H of a drawn pad is 120 px; a printed sheet's box can be the whole sheet
    # turned 45 degrees round an H of half its side, 0.35 of the box (70 px). An H under a fifth
    # of the box is not this pad's.
    gray = _drawn(H_OUTLINE, np.eye(2) * h_px / 60.0)
    got = refine_center(gray, (50.0, 50.0, 250.0, 250.0), (152.0, 148.0))
    if not refined:
        assert got is None
        return
    center, outline = known(got)
    assert math.dist(center, (150, 150)) < 1.5
    assert np.ptp(outline[:, 1]) == pytest.approx(h_px, abs=2.0)


def test_the_h_test_refuses_a_sheared_t() -> None:
    t = np.array([[0, 0], [42, 0], [42, 11], [26, 11], [26, 60], [16, 60], [16, 11], [0, 11]])
    assert find_h(_drawn(t.astype(float), np.array([[2.0, 1.0], [0.0, 2.0]])), oblique=True) == []


def test_bad_frames_and_names_are_refused() -> None:
    with pytest.raises(ValueError, match="unknown detector"):
        make_detector("yolo")
    for bad in (
        np.zeros((720, 900), np.uint8),
        np.zeros((720, 900, 3), np.float32),
        np.zeros((8, 8, 3), np.uint8),
    ):
        with pytest.raises(ValueError):
            make_detector("classical").detect(bad)
    with pytest.raises(FileNotFoundError, match="train it"):
        SsdDetector(DEFAULT_MODEL_PATH.with_name("missing.onnx"))


def test_runtime_never_imports_torch() -> None:
    code = (
        "import sys, numpy as np\n"
        "from drone_agent.vision.detectors import make_detector\n"
        "import drone_agent.vision.landing, drone_agent.vision.pipeline, drone_agent.vision.sources\n"
        "make_detector('ssd').detect(np.zeros((720, 900, 3), np.uint8))\n"
        "assert 'torch' not in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


def test_the_second_opinion_finds_an_upright_h_centred_on_a_proposal() -> None:
    gray = _drawn(H_OUTLINE, np.array([[2.0, 0.0], [0.0, 2.0]]))  # 84 x 120 px, on (150, 150)
    score, center, outline = known(classical_h_near(gray, np.array([70.0, 70.0, 230.0, 230.0])))
    assert score >= 0.9 and math.dist(center, (150, 150)) < 1.5
    assert outline[:, 1].min() == pytest.approx(90.0, abs=2.0)  # in frame pixels
    # A proposal off the H (its centre 60 px away) or on a sheared T gets no second opinion.
    assert classical_h_near(gray, np.array([150.0, 110.0, 270.0, 270.0])) is None
    t = np.array([[0, 0], [42, 0], [42, 11], [26, 11], [26, 60], [16, 60], [16, 11], [0, 11]])
    t_gray = _drawn(t.astype(float), np.array([[2.0, 0.0], [0.0, 2.0]]))
    assert classical_h_near(t_gray, np.array([70.0, 70.0, 230.0, 230.0])) is None


def test_each_detection_names_the_test_that_made_it(
    ssd: SsdDetector, renderer: CameraRenderer, world: World
) -> None:
    image, _ = _view(renderer, world, *VIEWS[1])
    assert {d.source for d in ssd.detect(image)} == {"ssd"}  # the verifier confirmed it
    classical = make_detector("classical", lens=renderer.calibration.model)
    assert {d.source for d in classical.detect(image)} == {"classical"}
