"""Train the SSD's second stage (:mod:`drone_agent.vision.verifier`) and export it to ONNX.

    nice -n 10 python -m drone_agent.vision.lab.train_verifier --seed 0

Steps: render ``--frames`` labelled training frames with :class:`SceneSampler`
(the ``train`` split, texture pools of seed ``seed + 1``, so other grounds
and pads than the SSD was trained on), run the committed SSD on each and
keep its ``PROPOSALS`` best boxes, add jittered copies of the true boxes and
a few random ones, label every box by its IoU with the pads (≥ 0.5 a pad,
< 0.35 not, between: box regression only; ``verifier.label_boxes``), cut the crops the runtime cuts
(:func:`~drone_agent.vision.verifier.crops`), cache them under
``data/vision/``, then train a small CNN (binary cross-entropy on the label,
smooth L1 on the box) with flips and quarter turns, the colour channels reordered
(an H is an H on a sheet of any colour) and a third of the crops at lower contrast, and export
``models/h_verifier.onnx`` and its metadata JSON, and quantize it to the int8
``models/h_verifier_int8.onnx`` the detector runs (:mod:`~drone_agent.vision.lab.quantize`).
Needs the ``train`` extra.

Hard negatives: from epoch ``--mine-from`` on, every epoch starts by scoring
all crops with the model so far; negatives it calls a pad with more than
``HARD_PROBABILITY`` are drawn ``--hard-weight`` times as often that epoch, and pads
it calls one with less than ``DOUBTED_PROBABILITY`` ``--doubted-weight`` times.
The false detections left after the first epochs are look-alikes (ladders,
crossed rings, parallel bars, letters), rare among the ~180 000 easy
negatives of ground and roof; uniform sampling barely trains on them. So the
scenes also carry ``--confusables`` extra look-alike textures (letters M, N,
U, W, ladders, bars, crosses: what got through before), and the cache is
named by the SSD whose proposals it holds.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import multiprocessing
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F  # noqa: N812
from torch import nn

from drone_agent.vision.detectors.ssd import DEFAULT_MODEL_PATH, SsdDetector
from drone_agent.vision.fisheye import CameraCalibration
from drone_agent.vision.lab.dataset import RENDER_VERSION, SceneSampler
from drone_agent.vision.lab.photo_frames import PhotoScenes, photo_set_key
from drone_agent.vision.lab.progress import Progress
from drone_agent.vision.lab.quantize import CALIBRATION_FRAMES, quantize_verifier
from drone_agent.vision.lab.train_model import fold_frozen_norms, load_onnx_weights, restore_norms
from drone_agent.vision.lab.training_options import parse_positive, recorded_path, training_parser
from drone_agent.vision.verifier import (
    BOX_SCALE,
    CROP_CONTEXT,
    CROP_SIZE,
    FLOAT_VERIFIER_PATH,
    NEG_IOU,
    POS_IOU,
    REST_BOX,
    crops,
    label_boxes,
)

PROPOSALS = 10  # the SSD's best boxes per frame learnt from (the runtime verifies verify_top)
PROPOSAL_THRESHOLD = 0.01
HARD_PROBABILITY = 0.2
# A pad the model so far calls one with less than this is drawn --doubted-weight times as often:
# on real photos the verifier doubted dim H's on coloured sheets and thin fonts far off normal.
DOUBTED_PROBABILITY = 0.9
# As many look-alike textures again as the scenes' 144 distractors: the false detections
# the first verifiers let through were mostly M, N and W letters and ladders.
CONFUSABLES = 144


def _conv(cin: int, cout: int, stride: int = 1) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(cin, cout, 3, stride, 1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True)
    )


class VerifierNet(nn.Module):
    """48 × 48 BGR crop → a logit of "H pad" and the pad's box in the crop (4)."""

    def __init__(self, width: int = 16) -> None:
        super().__init__()
        w = width
        self.features = nn.Sequential(
            _conv(3, w),
            _conv(w, 2 * w, 2),
            _conv(2 * w, 2 * w),
            _conv(2 * w, 4 * w, 2),
            _conv(4 * w, 4 * w),
            _conv(4 * w, 8 * w, 2),
            _conv(8 * w, 8 * w),
        )
        self.head = nn.Linear(8 * w, 5)

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        y = self.head(self.features(x).mean(dim=(2, 3)))
        return y[:, 0], y[:, 1:]


def _frame_boxes(
    rng: np.random.Generator, proposals: np.ndarray, truth: np.ndarray, size: tuple[int, int]
) -> np.ndarray:
    """The boxes to learn from in one frame: the SSD's, jittered true ones, random ones."""
    out = [proposals.reshape(-1, 4)]
    for b in truth:
        w, h = b[2] - b[0], b[3] - b[1]
        for _ in range(3):
            cx = (b[0] + b[2]) / 2 + rng.normal(0, 0.12) * w
            cy = (b[1] + b[3]) / 2 + rng.normal(0, 0.12) * h
            s = math.exp(rng.normal(0, 0.2))
            out.append(np.array([[cx - s * w / 2, cy - s * h / 2, cx + s * w / 2, cy + s * h / 2]]))
    for _ in range(2):
        side = math.exp(rng.uniform(math.log(12), math.log(300)))
        cx, cy = rng.uniform(0, size[0]), rng.uniform(0, size[1])
        out.append(np.array([[cx - side / 2, cy - side / 2, cx + side / 2, cy + side / 2]]))
    return np.concatenate(out)


@dataclass(frozen=True)
class CropSource:
    """What the cached crops are cut from: the frames' seed, their look-alikes, the SSD, and
    for frames of real photographs (:mod:`~drone_agent.vision.lab.photo_frames`) the photos."""

    seed: int
    confusables: int
    ssd_path: Path = DEFAULT_MODEL_PATH
    photos: Path | None = None

    @property
    def key(self) -> str:
        """Names the cache: crops cut by another SSD (other proposals) are other crops."""
        ssd = hashlib.sha256(self.ssd_path.read_bytes()).hexdigest()[:8]
        if self.photos is not None:
            return f"{photo_set_key(self.photos)}-seed{self.seed}-ssd{ssd}-c{CROP_SIZE}"
        return f"r{RENDER_VERSION}-seed{self.seed}-conf{self.confusables}-ssd{ssd}-c{CROP_SIZE}"


def _render_chunk(job: tuple[CropSource, int, int]) -> dict[str, np.ndarray]:
    source, start, n = job
    seed = source.seed
    sampler: SceneSampler | PhotoScenes = (
        PhotoScenes(source.photos, seed)
        if source.photos is not None
        else SceneSampler(
            CameraCalibration.load(), seed=seed + 1, split="train", confusables=source.confusables
        )
    )
    ssd = SsdDetector(source.ssd_path, threads=1, refine=False)
    all_crops, labels, targets, has_target = [], [], [], []
    for i in range(start, start + n):
        s = sampler.sample(i)
        rng = np.random.default_rng([seed, 5, i])
        proposals, _, _ = ssd.proposals(s.image, PROPOSAL_THRESHOLD, PROPOSALS)
        h, w = s.image.shape[:2]
        boxes = _frame_boxes(rng, proposals, s.boxes, (w, h))
        label, target, regress = label_boxes(boxes, s.boxes, s.ignore)
        all_crops.append(crops(s.image, boxes))
        labels.append(label)
        targets.append(target)
        has_target.append(regress)
    return {
        "crops": np.concatenate(all_crops),
        "labels": np.concatenate(labels),
        "targets": np.concatenate(targets),
        "regress": np.concatenate(has_target),
    }


CHUNK = 1000  # frames per cache file: asking for more frames renders only the new ones


def build_dataset(
    source: CropSource, frames: int, workers: int, cache_dir: Path
) -> dict[str, np.ndarray]:
    todo = [
        k
        for k in range(math.ceil(frames / CHUNK))
        if not _chunk_path(cache_dir, source, k, frames).exists()
    ]
    jobs = [
        (source, start, min(100, frames - start, (k + 1) * CHUNK - start))
        for k in todo
        for start in range(k * CHUNK, min(frames, (k + 1) * CHUNK), 100)
    ]
    if jobs:
        parts: dict[int, list[dict[str, np.ndarray]]] = {k: [] for k in todo}
        with (
            Progress(sum(j[2] for j in jobs), "render + propose") as bar,
            multiprocessing.get_context("spawn").Pool(workers) as pool,
        ):
            for job, part in zip(jobs, pool.imap(_render_chunk, jobs), strict=True):
                k = job[1] // CHUNK
                parts[k].append(part)
                bar.update(job[2])
                if len(parts[k]) == _jobs_in(k, frames):  # the chunk is complete: cache it
                    cache_dir.mkdir(parents=True, exist_ok=True)
                    np.savez(
                        _chunk_path(cache_dir, source, k, frames),
                        allow_pickle=True,
                        **{key: np.concatenate([p[key] for p in parts[k]]) for key in part},
                    )
                    parts[k] = []
    chunks = []
    for k in range(math.ceil(frames / CHUNK)):
        with np.load(_chunk_path(cache_dir, source, k, frames)) as z:
            chunks.append({key: z[key] for key in z.files})
    return {key: np.concatenate([c[key] for c in chunks]) for key in chunks[0]}


def _jobs_in(k: int, frames: int) -> int:
    return math.ceil((min(frames, (k + 1) * CHUNK) - k * CHUNK) / 100)


def _chunk_path(cache_dir: Path, source: CropSource, k: int, frames: int) -> Path:
    n = min(CHUNK, frames - k * CHUNK)
    return cache_dir / f"verifier-{source.key}-chunk{k}-n{n}.npz"


def _augment(
    x: torch.Tensor, t: torch.Tensor, gen: torch.Generator
) -> tuple[torch.Tensor, torch.Tensor]:
    """Flips and quarter turns of a batch of crops (B, 3, S, S) and their box targets (B, 4).

    Box corners are moved in the crop's unit square: targets are decoded, turned, re-encoded.
    """
    rest = torch.tensor(REST_BOX, dtype=t.dtype)
    b = t * BOX_SCALE + rest  # x0, y0, x1, y1 in [0, 1] of the crop
    if torch.rand(1, generator=gen).item() < 0.5:
        x = x.flip(3)
        b = torch.stack([1 - b[:, 2], b[:, 1], 1 - b[:, 0], b[:, 3]], 1)
    if torch.rand(1, generator=gen).item() < 0.5:
        x = x.flip(2)
        b = torch.stack([b[:, 0], 1 - b[:, 3], b[:, 2], 1 - b[:, 1]], 1)
    if torch.rand(1, generator=gen).item() < 0.5:  # transpose: x <-> y
        x = x.transpose(2, 3)
        b = b[:, [1, 0, 3, 2]]
    if torch.rand(1, generator=gen).item() < 0.5:  # a sheet of another colour: BGR reordered
        x = x[:, torch.randperm(3, generator=gen)]
    gain = 0.6 + 0.8 * torch.rand(x.shape[0], 1, 1, 1, generator=gen)
    # Low contrast, as a dim H on a coloured sheet: a third of the crops pulled to their mean.
    keep = 1.0 - (torch.rand(x.shape[0], 1, 1, 1, generator=gen) < 1 / 3) * 0.65 * torch.rand(
        x.shape[0], 1, 1, 1, generator=gen
    )
    mean = x.mean(dim=(1, 2, 3), keepdim=True)
    x = ((mean + (x - mean) * keep) * gain).clamp_(0, 1)
    return x, (b - rest) / BOX_SCALE


@torch.no_grad()
def _pad_probabilities(model: nn.Module, x_all: torch.Tensor, bf16: bool) -> torch.Tensor:
    """The model's pad probability for every cached crop (no augmentation)."""
    model.eval()
    out = []
    for chunk in x_all.split(2048):
        x = chunk.permute(0, 3, 1, 2).float().div_(255.0)
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
            logit, _ = model(x.contiguous(memory_format=torch.channels_last))
        out.append(torch.sigmoid(logit.float()))
    model.train()
    return torch.cat(out)


def _epoch_order(
    model: nn.Module,
    args: argparse.Namespace,
    epoch: int,
    x_all: torch.Tensor,
    y_all: torch.Tensor,
    gen: torch.Generator,
) -> tuple[torch.Tensor, tuple[int, int]]:
    """This epoch's crop indices, hard crops oversampled once mining starts; and how many
    hard negatives and hard positives there were."""
    n = len(y_all)
    if epoch + 1 < args.mine_from:
        return torch.randperm(n, generator=gen), (0, 0)
    p = _pad_probabilities(model, x_all, args.bf16)
    hard = (y_all == 0) & (p > HARD_PROBABILITY)
    doubted = (y_all == 1) & (p < DOUBTED_PROBABILITY)
    weights = torch.ones(n, dtype=torch.float64)
    weights[hard] = float(args.hard_weight)
    weights[doubted] = float(args.doubted_weight)
    order = torch.multinomial(weights, n, replacement=True, generator=gen)
    return order, (int(hard.sum()), int(doubted.sum()))


def train(args: argparse.Namespace) -> dict[str, object]:
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    t0 = time.monotonic()
    source = CropSource(args.seed, args.confusables, Path(args.ssd))
    data = build_dataset(source, args.frames, args.workers, Path(args.cache_dir))
    photo_source = CropSource(args.seed, 0, Path(args.ssd), Path(args.photos))
    if args.photo_frames:
        photo_data = build_dataset(
            photo_source, args.photo_frames, args.workers, Path(args.cache_dir)
        )
        data = {k: np.concatenate([data[k], photo_data[k]]) for k in data}
    render_s = time.monotonic() - t0
    x_all = torch.from_numpy(data["crops"])  # (N, S, S, 3) uint8
    y_all = torch.from_numpy(data["labels"].astype(np.int64))
    t_all = torch.from_numpy(data["targets"])
    r_all = torch.from_numpy(data["regress"])
    n = len(y_all)
    model = VerifierNet(args.width)
    folded = []
    if args.init:  # continue from an exported verifier, its norms folded into the convolutions
        load_onnx_weights(model, args.init, torch.zeros(1, 3, CROP_SIZE, CROP_SIZE))
        folded = fold_frozen_norms(model)
    opt = torch.optim.AdamW(model.parameters(), lr=args.lr, weight_decay=1e-4)
    steps_per_epoch = math.ceil(n / args.batch)
    total = steps_per_epoch * args.epochs
    gen = torch.Generator().manual_seed(args.seed)
    history: list[tuple[float, float]] = []
    hard_negatives: list[int] = []
    doubted_positives: list[int] = []
    step = 0
    t1 = time.monotonic()
    with Progress(total, "train verifier") as bar:
        for epoch in range(args.epochs):
            order, (n_hard, n_doubted) = _epoch_order(model, args, epoch, x_all, y_all, gen)
            hard_negatives.append(n_hard)
            doubted_positives.append(n_doubted)
            model.train()
            for idx in order.split(args.batch):
                frac = step / total
                lr = args.lr * min(1.0, (step + 1) / 200) * 0.5 * (1 + math.cos(math.pi * frac))
                for g in opt.param_groups:
                    g["lr"] = lr
                x = x_all[idx].permute(0, 3, 1, 2).float().div_(255.0)
                x, tgt = _augment(x, t_all[idx], gen)
                y, reg = y_all[idx], r_all[idx]
                with torch.autocast("cpu", dtype=torch.bfloat16, enabled=args.bf16):
                    logit, delta = model(x.contiguous(memory_format=torch.channels_last))
                logit, delta = logit.float(), delta.float()
                valid = y >= 0
                cls = F.binary_cross_entropy_with_logits(logit[valid], y[valid].float())
                box = (
                    F.smooth_l1_loss(delta[reg], tgt[reg], beta=0.1)
                    if bool(reg.any())
                    else logit.sum() * 0.0
                )
                loss = cls + box
                opt.zero_grad(set_to_none=True)
                loss.backward()
                opt.step()
                step += 1
                history.append((cls.item(), box.item()))
                recent = np.mean(history[-100:], axis=0)
                bar.update(
                    1, epoch=epoch + 1, hard=n_hard, doubted=n_doubted, cls=recent[0], box=recent[1]
                )
    train_s = time.monotonic() - t1
    restore_norms(folded)
    model.eval()
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    torch.onnx.export(
        model,
        (torch.zeros(1, 3, CROP_SIZE, CROP_SIZE),),
        str(out),
        input_names=["crops"],
        output_names=["logits", "boxes"],
        dynamic_axes={"crops": {0: "n"}, "logits": {0: "n"}, "boxes": {0: "n"}},
        opset_version=17,
        dynamo=False,
    )
    last = np.mean(history[-200:], axis=0)
    meta = {
        "crop_size": CROP_SIZE,
        "crop_context": CROP_CONTEXT,
        "input": "BGR crops, uint8 / 255, NCHW (drone_agent.vision.verifier.crops)",
        "proposals": PROPOSALS,
        "proposal_threshold": PROPOSAL_THRESHOLD,
        "iou": {"pad": POS_IOU, "not": NEG_IOU},
        "width": args.width,
        "seed": args.seed,
        "frames": args.frames,
        "confusables": args.confusables,
        "photos": recorded_path(args.photos) if args.photo_frames else None,
        "photo_frames": args.photo_frames,
        "photo_crops": photo_source.key if args.photo_frames else None,
        "init": recorded_path(args.init),
        "ssd": source.key,
        "crops": int(n),
        "positives": int((y_all == 1).sum()),
        "negatives": int((y_all == 0).sum()),
        "epochs": args.epochs,
        "batch": args.batch,
        "lr": args.lr,
        "bf16": args.bf16,
        "mine_from": args.mine_from,
        "hard_weight": args.hard_weight,
        "hard_probability": HARD_PROBABILITY,
        "hard_negatives_per_epoch": hard_negatives,
        "doubted_weight": args.doubted_weight,
        "doubted_probability": DOUBTED_PROBABILITY,
        "doubted_positives_per_epoch": doubted_positives,
        "render_minutes": round(render_s / 60, 1),
        "train_minutes": round(train_s / 60, 1),
        "final_loss": {"cls": round(float(last[0]), 4), "box": round(float(last[1]), 4)},
        "torch": torch.__version__,
    }
    out.with_suffix(".json").write_text(json.dumps(meta, indent=2) + "\n")
    # Calibrated on the run's own frames at most (a recipe in miniature stays one).
    calibration_frames = min(CALIBRATION_FRAMES, args.frames)
    quantize_verifier(out, frames=calibration_frames, seed=args.seed, ssd_path=Path(args.ssd))
    return meta


def main(argv: list[str] | None = None) -> None:
    p = training_parser(__doc__, ("frames", 16000), epochs=6, batch=256, out=FLOAT_VERIFIER_PATH)
    p.add_argument("--width", type=int, default=16, help="channels of the first layer")
    p.add_argument("--workers", type=int, default=2, help="processes rendering frames")
    p.add_argument(
        "--confusables",
        type=int,
        default=CONFUSABLES,
        help="extra look-alike textures (letters M N U W, ladders, bars, crosses) in the scenes",
    )
    p.add_argument(
        "--ssd", default=str(DEFAULT_MODEL_PATH), help="the SSD whose proposals are learnt from"
    )
    p.add_argument("--photo-frames", type=int, default=0, help="training frames made from --photos")
    p.add_argument("--init", help="continue from this exported verifier (.onnx)")
    p.add_argument(
        "--mine-from", type=int, default=3, help="first epoch that oversamples hard negatives"
    )
    p.add_argument(
        "--hard-weight", type=int, default=4, help="how much more often a hard negative is drawn"
    )
    p.add_argument(
        "--doubted-weight",
        type=int,
        default=1,
        help="how much more often a pad the model doubts (< 0.9) is drawn once mining starts",
    )
    args = parse_positive(
        p,
        argv,
        "frames",
        "epochs",
        "batch",
        "threads",
        "workers",
        "width",
        "mine_from",
        "hard_weight",
        "doubted_weight",
    )
    if args.confusables < 0:
        p.error("--confusables must not be negative")
    if args.photo_frames < 0:
        p.error("--photo-frames must not be negative")
    print(json.dumps(train(args)))


if __name__ == "__main__":
    main()
