"""The training commands end to end, in miniature: render, train, export, run with onnxruntime.

The committed models come from ``python -m drone_agent.vision.lab.train`` and
``train_verifier`` (MODEL.md); these runs are far too short to learn anything, but they
go through every step of the recipe, and the runtime detector takes what they export.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from drone_agent.vision.detectors import make_detector
from drone_agent.vision.detectors.ssd import SsdDetector
from drone_agent.vision.fisheye import CameraCalibration
from drone_agent.vision.lab.dataset import SceneSampler
from tests.support.services import service_missing

pytestmark = pytest.mark.slow


@pytest.fixture(autouse=True)
def _torch() -> None:
    if importlib.util.find_spec("torch") is None:  # `make test` installs the train extra
        service_missing("PyTorch (pip install -e '.[train]')")


def _train_ssd(out: Path, cache: Path, *extra: str) -> None:
    from drone_agent.vision.lab import train

    train.main(
        ["--seed", "3", "--samples", "48", "--epochs", "1", "--batch", "16", "--threads", "1"]
        + ["--cache-dir", str(cache), "--out", str(out), *extra]
    )


def test_the_ssd_recipe_is_reproducible_from_its_seed_and_runs_in_the_detector(
    tmp_path: Path,
) -> None:
    first, second = tmp_path / "a.onnx", tmp_path / "b.onnx"
    _train_ssd(first, tmp_path / "cache-a")
    _train_ssd(second, tmp_path / "cache-b")  # rendered afresh too
    assert first.read_bytes() == second.read_bytes()
    record = json.loads(first.with_suffix(".json").read_text())
    assert (record["seed"], record["samples"], record["steps_done"]) == (3, 48, 3)

    frame = SceneSampler(CameraCalibration.load(), seed=5, split="eval").sample(0, True).image
    detector = make_detector("ssd", model_path=str(first), verifier_path=None, score_threshold=0.0)
    detections = detector.detect(frame)
    assert detections, "the exported network proposes nothing"
    for d in detections:
        x0, y0, x1, y1 = d.box_px
        assert 0 <= d.score <= 1 and x1 > x0 and y1 > y0


def test_a_continued_run_draws_hard_frames_and_records_how_its_model_was_made(
    tmp_path: Path,
) -> None:
    first, second = tmp_path / "a.onnx", tmp_path / "b.onnx"
    cache = tmp_path / "cache"
    _train_ssd(first, cache)
    small = "0.03,0.1,0.2,0.38,0.6,0.85,1"  # smaller first-map anchors than the first run's
    _train_ssd(
        second,
        cache,
        "--init",
        str(first),
        "--epochs",
        "2",
        "--hard-from",
        "1",
        "--anchor-scales",
        small,
    )
    record = json.loads(second.with_suffix(".json").read_text())
    assert record["anchors"]["scales"] == [float(x) for x in small.split(",")]
    assert record["steps_done"] == 6 and record["hard_from"] == 1
    assert record["command"].startswith("python -m drone_agent.vision.lab.train --seed 3")
    assert "--hard-from 1" in record["command"]
    # The lineage: the run it continued, whose own record had no earlier stages.
    (stage,) = record["stages"]
    assert stage["init"] is None and stage["steps_done"] == 3 and "stages" not in stage
    assert second.read_bytes() != first.read_bytes()  # it trained on from the first
    # The runtime loads it, with the anchors it was trained on.
    detector = make_detector("ssd", model_path=str(second), verifier_path=None)
    assert isinstance(detector, SsdDetector) and detector.spec.scales[0] == 0.03


def test_the_verifier_recipe_exports_a_second_stage_the_detector_takes(tmp_path: Path) -> None:
    from drone_agent.vision.lab import train_verifier

    out = tmp_path / "verifier.onnx"
    train_verifier.main(
        ["--seed", "3", "--frames", "16", "--epochs", "1", "--batch", "64", "--workers", "1"]
        + ["--threads", "1", "--cache-dir", str(tmp_path / "cache"), "--out", str(out)]
    )
    record = json.loads(out.with_suffix(".json").read_text())
    assert record["crops"] > record["positives"] > 0
    frame = SceneSampler(CameraCalibration.load(), seed=5, split="eval").sample(0, True).image
    for path in (out, tmp_path / "verifier_int8.onnx"):  # and the int8 copy the detector runs
        detector = make_detector("ssd", verifier_path=str(path), score_threshold=0.0)
        scores = np.array([d.score for d in detector.detect(frame)])
        assert len(scores) and np.all((scores >= 0) & (scores <= 1))
    quantized = json.loads((tmp_path / "verifier_int8.json").read_text())["quantized"]
    assert quantized["calibration_frames"] == 16 and quantized["from"] == out.name


def test_a_verifier_continued_from_the_committed_one_on_photo_frames_starts_where_it_left(
    tmp_path: Path,
) -> None:
    """``--init`` loads the exported verifier (its convolutions and its linear head) exactly:
    a run that cannot move the weights exports the model it started from."""
    import onnxruntime as ort

    from drone_agent.vision.lab import train_verifier
    from drone_agent.vision.verifier import FLOAT_VERIFIER_PATH

    out = tmp_path / "verifier.onnx"
    train_verifier.main(
        ["--seed", "3", "--frames", "8", "--photo-frames", "8", "--epochs", "1", "--lr", "1e-12"]
        + ["--batch", "64", "--workers", "1", "--threads", "1", "--init", str(FLOAT_VERIFIER_PATH)]
        + ["--cache-dir", str(tmp_path / "cache"), "--out", str(out)]
    )
    record = json.loads(out.with_suffix(".json").read_text())
    assert record["photo_frames"] == 8 and record["photo_crops"].startswith("photos")
    # Paths inside the repository are recorded from its root: the record reads the same anywhere.
    assert record["init"] == "drone_agent/vision/models/h_verifier.onnx"
    assert record["photos"] == "drone_agent/vision/lab/backgrounds/px4_train"
    crops = np.random.default_rng(0).random((16, 3, 48, 48), dtype=np.float32)
    ran = [
        ort.InferenceSession(str(m)).run(None, {"crops": crops}) for m in (out, FLOAT_VERIFIER_PATH)
    ]
    for a, b in zip(*ran, strict=True):
        assert np.allclose(a, b, atol=1e-4)
    assert record["crops"] > 8 * 10  # the photo frames' crops were learnt from beside the renders'


def test_the_ssd_recipe_takes_frames_of_real_photos(tmp_path: Path) -> None:
    out = tmp_path / "a.onnx"
    _train_ssd(out, tmp_path / "cache", "--photo-samples", "16")
    record = json.loads(out.with_suffix(".json").read_text())
    assert record["photo_samples"] == 16
    assert record["photos"] == "drone_agent/vision/lab/backgrounds/px4_train"
    assert record["steps_done"] == 4  # 48 renders and 16 photo frames, 16 a batch
    assert list((tmp_path / "cache").glob("photos*-n16-s300.npz"))


def test_hard_frames_are_drawn_more_often_but_never_more_than_the_cap() -> None:
    import torch

    from drone_agent.vision.lab.train_model import hard_frame_order

    loss = torch.ones(1000, dtype=torch.float64)
    loss[:10] = 100.0  # hard: 50 times the mean, capped at 4
    loss[10:20] = 0.0  # learnt: still drawn now and then
    order = hard_frame_order(loss, 4.0, torch.Generator().manual_seed(0))
    counts = torch.bincount(order, minlength=1000).double()
    assert len(order) == 1000
    hard, learnt, rest = counts[:10].mean(), counts[10:20].mean(), counts[20:].mean()
    # Weights 4, 0.25 and 0.5 (the loss over the mean of 1.98): 8 and 0.5 times the rest.
    assert 5.0 < hard / rest < 11.0
    assert 0.0 < learnt < rest


def test_the_verifier_draws_pads_it_doubts_and_negatives_it_believes_more_often() -> None:
    import argparse

    import torch

    from drone_agent.vision.lab import train_verifier as tv

    class Fixed(torch.nn.Module):
        """Calls crop k a pad with the probability its first pixel encodes."""

        def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
            p = x[:, 0, 0, 0].clamp(0.01, 0.99)
            return torch.log(p / (1 - p)), torch.zeros(len(x), 4)

    n = 3000
    y = torch.zeros(n, dtype=torch.int64)
    y[:1500] = 1
    p = torch.full((n,), 0.5)
    p[:100] = 0.3  # pads it doubts
    p[100:1500] = 0.99  # pads it knows
    p[1500:1600] = 0.6  # negatives it believes are pads
    p[1600:] = 0.05
    x = (p * 255).round().to(torch.uint8)[:, None, None, None].expand(n, 48, 48, 3).contiguous()
    args = argparse.Namespace(mine_from=1, hard_weight=4, doubted_weight=3, bf16=False)
    order, (hard, doubted) = tv._epoch_order(
        Fixed(), args, 0, x, y, torch.Generator().manual_seed(0)
    )
    assert (hard, doubted) == (100, 100)
    counts = torch.bincount(order, minlength=n).double()
    known, easy = counts[100:1500].mean(), counts[1600:].mean()
    assert 2.0 < counts[:100].mean() / known < 4.0
    assert 3.0 < counts[1500:1600].mean() / easy < 5.0
    early, (h0, d0) = tv._epoch_order(
        Fixed(), argparse.Namespace(mine_from=2), 0, x, y, torch.Generator()
    )
    assert sorted(early.tolist()) == list(range(n)) and (h0, d0) == (0, 0)


def test_the_verifier_sees_crops_in_other_colours_and_at_low_contrast_with_their_boxes() -> None:
    import torch

    from drone_agent.vision.lab import train_verifier as tv

    gen = torch.Generator().manual_seed(1)
    x = torch.zeros(64, 3, 48, 48)
    x[:, 0] = 0.8  # a blue sheet
    x[:, :, 16:32, 16:32] = 1.0  # with a white square on it
    rest = torch.zeros(64, 4)
    orders, contrasts = set(), []
    for _ in range(40):
        out, t = tv._augment(x.clone(), rest.clone(), gen)
        assert torch.allclose(t, torch.zeros_like(t), atol=1e-5)  # a centred box stays centred
        orders.add(int(out[:, :, 0, 0].mean(0).argmax()))  # the channel that carries the blue
        spread = out.amax(dim=(1, 2, 3)) - out.amin(dim=(1, 2, 3))
        contrasts.append(spread / out.mean(dim=(1, 2, 3)).clamp_min(1e-6))
    assert orders == {0, 1, 2}
    c = torch.cat(contrasts)
    assert c.min() < 0.6 * c.median()  # some crops are pulled towards their mean


@pytest.mark.parametrize(
    "bad",
    [
        ["--data-seeds", "0,x"],
        ["--data-seeds", "2,2"],
        ["--hard-from", "-1"],
        ["--hard-cap", "0.5"],
        ["--samples", "0"],
        ["--photo-samples", "-1"],
        ["--anchor-scales", "x"],
        ["--anchor-scales", "0.05,0.1"],  # one per map and one above: seven
        ["--anchor-scales", "0.1,0.05,0.2,0.38,0.6,0.85,1"],  # not increasing
    ],
)
def test_bad_training_options_are_refused_before_anything_is_rendered(
    bad: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from drone_agent.vision.lab import train

    with pytest.raises(SystemExit) as exc:
        train.main([*bad, "--cache-dir", str(tmp_path / "cache")])
    assert exc.value.code == 2
    assert "error:" in capsys.readouterr().err
    assert not (tmp_path / "cache").exists()


def test_a_continued_run_trains_with_its_norms_folded_and_saves_them_back() -> None:
    import torch

    from drone_agent.vision.anchors import AnchorSpec
    from drone_agent.vision.lab.ssd_net import SSDLite
    from drone_agent.vision.lab.train_model import fold_frozen_norms, restore_norms

    torch.manual_seed(0)
    model = SSDLite(width=0.5, spec=AnchorSpec.for_input(160))
    for m in model.modules():  # norms as an exported model leaves them: any scale and shift
        if isinstance(m, torch.nn.BatchNorm2d):
            assert m.running_mean is not None and m.running_var is not None
            with torch.no_grad():
                m.weight.uniform_(0.5, 1.5)
                m.bias.uniform_(-0.2, 0.2)
                m.running_mean.uniform_(-0.1, 0.1)
                m.running_var.uniform_(0.5, 2.0)
    model.eval()
    x = torch.rand(2, 3, 160, 160)
    keys = set(model.state_dict())
    with torch.no_grad():
        before = model(x)
        folded = fold_frozen_norms(model)
        assert not any(isinstance(m, torch.nn.BatchNorm2d) for m in model.modules())
        during = model(x)
        restore_norms(folded)
        after = model(x)
    assert len(folded) > 50
    for b, d, a in zip(before, during, after, strict=True):
        assert torch.allclose(b, d, atol=1e-4) and torch.allclose(b, a, atol=1e-4)
    assert set(model.state_dict()) == keys  # a checkpoint loads into a fresh SSDLite
