"""Train the H-pad detector from scratch on rendered frames and export it to ONNX.

    nice -n 10 python -m drone_agent.vision.lab.train --seed 0

Steps: render ``--samples`` labelled frames with :class:`SceneSampler`
(cached under ``data/vision/``), train :class:`SSDLite` (focal loss on the
class, smooth L1 on box and centre) with AdamW and a cosine schedule,
augmenting with flips and with blurred and brightness-changed copies (as the
paper did), then export ``drone_agent/vision/models/ssd_hpad.onnx`` and its
metadata JSON. Needs the ``train`` extra (torch, onnx); nothing at runtime
imports this module. The same seed gives the same data and the same run.
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import sys
import time
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F  # noqa: N812

from drone_agent.vision.anchors import AnchorSpec, make_anchors
from drone_agent.vision.lab.dataset import number_list, seed_list
from drone_agent.vision.lab.progress import Progress
from drone_agent.vision.lab.ssd_net import SSDLite
from drone_agent.vision.lab.train_data import RenderedFrames, build_dataset
from drone_agent.vision.lab.train_model import (
    focal_loss,
    fold_frozen_norms,
    hard_frame_order,
    load_onnx_weights,
    restore_norms,
)
from drone_agent.vision.lab.training_options import parse_positive, recorded_path, training_parser

MODELS_DIR = Path(__file__).resolve().parent.parent / "models"
DEFAULT_MODEL = MODELS_DIR / "ssd_hpad.onnx"


def train(args: argparse.Namespace) -> dict[str, object]:
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    spec = AnchorSpec.for_input(args.input_size, args.anchor_scales)
    anchors = make_anchors(spec)
    t0 = time.monotonic()
    data = build_dataset(
        args.data_seeds or [args.seed],
        args.samples,
        spec.input_size,
        Path(args.cache_dir),
        Path(args.photos),
        args.photo_samples,
    )
    render_s = time.monotonic() - t0
    ds = RenderedFrames(data, anchors, args.seed, args.min_positives)
    model = SSDLite(width=args.width, spec=spec)
    frozen_norms = bool(args.init) and args.init.endswith(".onnx")
    if frozen_norms:  # continue from an exported model (more time on a busy machine)
        load_onnx_weights(model, args.init, torch.zeros(1, 3, spec.input_size, spec.input_size))
    elif args.init:  # or from a checkpoint of an earlier run
        model.load_state_dict(torch.load(args.init, map_location="cpu"))
    folded = fold_frozen_norms(model) if frozen_norms else []
    # Module.to takes memory_format (torch's documented call); its type overloads leave it out.
    model = model.to(memory_format=torch.channels_last)  # type: ignore[call-overload]
    opt = torch.optim.AdamW(model.parameters(), lr=args.lr, weight_decay=args.weight_decay)
    steps_per_epoch = math.ceil(len(ds) / args.batch)
    total = steps_per_epoch * args.epochs
    warmup = min(100, total // 10)

    budget_s = args.max_minutes * 60.0 if args.max_minutes else None

    def progress(step: int) -> float:
        """Fraction of the run done: by steps, or by time under a time budget (a shared, loaded CPU)."""
        frac = step / total
        if budget_s is not None:
            frac = max(frac, (time.monotonic() - t1) / budget_s)
        return min(frac, 1.0)

    def lr_at(step: int) -> float:
        frac = progress(step)
        if frac < 0.03:
            return args.lr * max(frac / 0.03, 1.0 / max(1, warmup))
        return args.lr * 0.5 * (1 + math.cos(math.pi * (frac - 0.03) / 0.97))

    step = 0
    history = []
    # Each frame's latest loss: from --hard-from on, frames are drawn in proportion to it
    # (capped), so the rare hard ones (pads at the fisheye's rim, small, low-contrast) are
    # seen more than once an epoch.
    frame_loss = torch.ones(len(ds), dtype=torch.float64)
    gen = torch.Generator().manual_seed(args.seed)
    t1 = time.monotonic()
    with Progress(total, "train") as bar:
        for epoch in range(args.epochs):
            if progress(step) >= 1.0:
                break
            ds.epoch = epoch
            hard = args.hard_from is not None and epoch >= args.hard_from
            if hard:
                order = hard_frame_order(frame_loss, args.hard_cap, gen)
                loader = torch.utils.data.DataLoader(
                    torch.utils.data.Subset(ds, order.tolist()), batch_size=args.batch
                )
            else:
                loader = torch.utils.data.DataLoader(
                    ds,
                    batch_size=args.batch,
                    shuffle=True,
                    generator=torch.Generator().manual_seed(args.seed * 1000 + epoch),
                )
            model.train()
            for x, labels, targets, index in loader:
                for g in opt.param_groups:
                    g["lr"] = lr_at(step)
                # bfloat16 on the CPU's matrix units (AMX) is ~3x faster than float32 here; weights stay float32.
                with torch.autocast("cpu", dtype=torch.bfloat16, enabled=args.bf16):
                    scores, deltas = model(x.contiguous(memory_format=torch.channels_last))
                scores, deltas = scores.float(), deltas.float()
                pos = labels == 1
                npos = max(1.0, float(pos.sum()))
                cls = focal_loss(scores, labels) / npos
                reg = F.smooth_l1_loss(deltas[pos], targets[pos], reduction="sum", beta=0.5) / npos
                loss = cls + reg
                with torch.no_grad():
                    per_frame = focal_loss(scores, labels, per_frame=True)
                    d = F.smooth_l1_loss(deltas, targets, reduction="none", beta=0.5).sum(-1)
                    per_frame += (d * pos.float()).sum(-1)
                    frame_loss[index] = (per_frame / pos.sum(-1).clamp(min=1)).double()
                opt.zero_grad(set_to_none=True)
                loss.backward()
                torch.nn.utils.clip_grad_norm_(model.parameters(), 10.0)
                opt.step()
                step += 1
                history.append((cls.item(), reg.item()))
                recent = np.mean(history[-50:], axis=0)
                bar.update(1, epoch=epoch + 1, cls=recent[0], reg=recent[1])
                if progress(step) >= 1.0:
                    break
    train_s = time.monotonic() - t1
    restore_norms(folded)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    model = model.to(memory_format=torch.contiguous_format).eval()
    checkpoint = Path(args.cache_dir) / f"{out.stem}-seed{args.seed}.pt"
    torch.save(model.state_dict(), checkpoint)
    torch.onnx.export(
        model,
        (torch.zeros(1, 3, spec.input_size, spec.input_size),),
        str(out),
        input_names=["image"],
        output_names=["scores", "deltas"],
        opset_version=17,
        dynamo=False,
    )
    meta = {
        "input_size": spec.input_size,
        "input": "BGR, uint8 / 255, NCHW, the whole frame squashed to a square (cv2.INTER_AREA)",
        "anchors": {
            "feature_sizes": list(spec.feature_sizes),
            "scales": list(spec.scales),
            "aspect_ratios": list(spec.aspect_ratios),
        },
        "width_multiplier": args.width,
        "seed": args.seed,
        "init": recorded_path(args.init),
        "min_positives": args.min_positives,
        "samples": args.samples,
        "photos": recorded_path(args.photos) if args.photo_samples else None,
        "photo_samples": args.photo_samples,
        "data_seeds": args.data_seeds or [args.seed],
        "hard_from": args.hard_from,
        "hard_cap": args.hard_cap,
        "epochs": args.epochs,
        "max_minutes": args.max_minutes,
        "steps_done": step,
        "images_seen": step * args.batch,
        "batch": args.batch,
        "bf16": args.bf16,
        "lr": args.lr,
        "render_minutes": round(render_s / 60, 1),
        "train_minutes": round(train_s / 60, 1),
        "final_loss": {
            "cls": round(float(np.mean(history[-100:], axis=0)[0]), 4),
            "reg": round(float(np.mean(history[-100:], axis=0)[1]), 4),
        },
        "torch": torch.__version__,
        "command": args.command,
        "stages": _lineage(args.init),
    }
    out.with_suffix(".json").write_text(json.dumps(meta, indent=2) + "\n")
    return meta


def _lineage(init: str | None) -> list[dict[str, object]]:
    """The runs an exported ``--init`` model came from, oldest first (its JSON's ``stages``
    and then the JSON itself), so that a model's record says how to make it from scratch."""
    if not init or not init.endswith(".onnx"):
        return []
    record = Path(init).with_suffix(".json")
    if not record.exists():
        return []
    prior = json.loads(record.read_text())
    return [*prior.pop("stages", []), prior]


def main(argv: list[str] | None = None) -> None:
    p = training_parser(__doc__, ("samples", 16000), epochs=9, batch=32, out=DEFAULT_MODEL)
    p.add_argument("--weight-decay", type=float, default=1e-4)
    p.add_argument("--width", type=float, default=0.5, help="MobileNetV2 width multiplier")
    p.add_argument(
        "--max-minutes", type=float, help="stop after this long, the schedule following the clock"
    )
    p.add_argument(
        "--init", help="start from this checkpoint (.pt, saved next to the data cache by a run)"
    )
    p.add_argument(
        "--input-size",
        type=int,
        default=300,
        help="the square network input, pixels (the whole frame is squashed to it; the maps "
        "and anchors follow)",
    )
    p.add_argument(
        "--anchor-scales",
        type=number_list,
        help="seven increasing anchor sizes, fractions of the input: the six maps' and one "
        "above (default 0.05,0.1,0.2,0.38,0.6,0.85,1)",
    )
    p.add_argument(
        "--min-positives",
        type=int,
        default=3,
        help="anchors each pad teaches through at the least (1: SSD's best-anchor rule)",
    )
    p.add_argument(
        "--data-seeds",
        type=seed_list,
        help="train on the frames of these seeds, --samples each (default: --seed's)",
    )
    p.add_argument(
        "--hard-from",
        type=int,
        help="from this epoch (0-based) on, draw frames in proportion to their last loss",
    )
    p.add_argument(
        "--hard-cap", type=float, default=4.0, help="at most this many times the mean draw"
    )
    p.add_argument(
        "--photo-samples", type=int, default=0, help="training frames made from --photos"
    )
    args = parse_positive(p, argv, "samples", "epochs", "batch", "threads", "min_positives")
    if args.input_size < 128:
        p.error("--input-size must be at least 128")
    if args.hard_from is not None and args.hard_from < 0:
        p.error("--hard-from must not be negative")
    if args.photo_samples < 0:
        p.error("--photo-samples must not be negative")
    if args.hard_cap < 1.0:
        p.error("--hard-cap must be at least 1")
    try:
        AnchorSpec.for_input(args.input_size, args.anchor_scales)
    except ValueError as e:
        p.error(str(e))
    args.command = shlex.join(
        ["python", "-m", "drone_agent.vision.lab.train", *(sys.argv[1:] if argv is None else argv)]
    )
    print(json.dumps(train(args)))


if __name__ == "__main__":
    main()
