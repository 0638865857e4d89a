"""Train the H-pad detector from scratch on rendered frames and export it to ONNX.

    nice -n 10 python -m drone_agent.vision.train --seed 0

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

import cv2
import numpy as np
import torch
import torch.nn.functional as F  # noqa: N812

from drone_agent.sim.camera.effects import line_kernel
from drone_agent.vision.anchors import (
    AnchorSpec,
    anchors_as_corners,
    iou_matrix,
    make_anchors,
    match,
)
from drone_agent.vision.dataset import (
    RENDER_VERSION,
    SceneSampler,
    number_list,
    resize_for_net,
    seed_list,
)
from drone_agent.vision.fisheye import CameraCalibration
from drone_agent.vision.progress import Progress
from drone_agent.vision.ssd_net import SSDLite

MODELS_DIR = Path(__file__).with_name("models")
DEFAULT_MODEL = MODELS_DIR / "ssd_hpad.onnx"
CACHE_DIR = Path("data") / "vision"


CHUNK = 2000


def build_dataset(
    seeds: list[int], samples: int, size: int, cache_dir: Path
) -> dict[str, np.ndarray]:
    """Render (or load from the cache) ``samples`` training frames of each seed at network size,
    JPEG-encoded.

    Frames are cached in chunks of ``CHUNK`` (sample ``i`` of a seed never changes),
    so asking for more samples renders only the new chunks.
    """
    chunks = [
        _chunk(seed, k, min(CHUNK, samples - k * CHUNK), size, cache_dir)
        for seed in seeds
        for k in range(math.ceil(samples / CHUNK))
    ]
    out: dict[str, np.ndarray] = {}
    for key in ("jpeg", "boxes", "centers", "ignore"):
        out[key] = np.concatenate([c[key] for c in chunks])
    for end, key in (("jpeg_end", "jpeg"), ("box_end", "boxes"), ("ignore_end", "ignore")):
        offsets = np.cumsum([0] + [len(c[key]) for c in chunks[:-1]])
        out[end] = np.concatenate([c[end] + off for c, off in zip(chunks, offsets, strict=True)])
    return out


def _chunk(seed: int, k: int, n: int, size: int, cache_dir: Path) -> dict[str, np.ndarray]:
    path = cache_dir / f"train-r{RENDER_VERSION}-seed{seed}-chunk{k}-n{n}-s{size}.npz"
    if path.exists():
        with np.load(path) as z:
            return {key: z[key] for key in z.files}
    sampler = SceneSampler(CameraCalibration.load(), seed=seed, split="train")
    jpegs, boxes, centers, ignores = [], [], [], []
    sx, sy = size / sampler.calibration.model.width, size / sampler.calibration.model.height
    scale4 = np.array([sx, sy, sx, sy], np.float32)
    with Progress(n, f"render chunk {k}") as bar:
        for i in range(k * CHUNK, k * CHUNK + n):
            s = sampler.sample(i)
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
    np.savez(path, **data)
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


def focal_loss(
    logits: torch.Tensor,
    labels: torch.Tensor,
    alpha: float = 0.25,
    gamma: float = 2.0,
    per_frame: bool = False,
) -> torch.Tensor:
    valid = labels >= 0
    y = (labels == 1).float()
    p = torch.sigmoid(logits)
    ce = F.binary_cross_entropy_with_logits(logits, y, reduction="none")
    pt = p * y + (1 - p) * (1 - y)
    w = (alpha * y + (1 - alpha) * (1 - y)) * (1 - pt).pow(gamma)
    loss = w * ce * valid.float()
    return loss.sum(-1) if per_frame else loss.sum()


def hard_frame_order(
    frame_loss: torch.Tensor, cap: float, generator: torch.Generator
) -> torch.Tensor:
    """An epoch's frames, drawn with replacement in proportion to their last loss.

    The weight is the loss over the mean, between a quarter and ``cap``: an easy frame is
    still seen now and then, and a frame whose pad cannot be learnt (a sliver at the rim)
    cannot take the epoch over.
    """
    weights = (frame_loss / frame_loss.mean()).clamp(0.25, cap)
    return torch.multinomial(weights, len(frame_loss), replacement=True, generator=generator)


def load_onnx_weights(model: SSDLite, path: str) -> None:
    """Start from an exported model: its convolutions carry the batch norms folded in.

    Convolutions are matched in execution order; each batch norm becomes the
    identity plus the folded bias (``fold_frozen_norms`` then moves it into the convolution).
    """
    import onnx
    from onnx import numpy_helper

    graph = onnx.load(path).graph
    weights = {i.name: numpy_helper.to_array(i) for i in graph.initializer}
    nodes = [n for n in graph.node if n.op_type == "Conv"]
    order: list[torch.nn.Conv2d] = []
    hooks = [
        m.register_forward_hook(lambda mod, _i, _o: order.append(mod))
        for m in model.modules()
        if isinstance(m, torch.nn.Conv2d)
    ]
    model.eval()
    with torch.no_grad():
        model(torch.zeros(1, 3, model.spec.input_size, model.spec.input_size))
    for h in hooks:
        h.remove()
    if len(order) != len(nodes):
        raise ValueError(
            f"{path} does not match this architecture ({len(nodes)} vs {len(order)} convolutions)"
        )
    norm_after = {}
    for seq in model.modules():
        if isinstance(seq, torch.nn.Sequential):
            mods = list(seq)
            for a, b in zip(mods, mods[1:], strict=False):
                if isinstance(a, torch.nn.Conv2d) and isinstance(b, torch.nn.BatchNorm2d):
                    norm_after[a] = b
    with torch.no_grad():
        for conv, node in zip(order, nodes, strict=True):
            conv.weight.copy_(torch.tensor(weights[node.input[1]]))
            bias = torch.tensor(weights[node.input[2]])
            if conv.bias is not None:
                conv.bias.copy_(bias)
            else:
                bn = norm_after[conv]
                bn.weight.fill_(1.0)
                bn.bias.copy_(bias)
                bn.running_mean.zero_()
                bn.running_var.fill_(1.0 - bn.eps)


FoldedNorm = tuple[torch.nn.Sequential, int]


def fold_frozen_norms(model: SSDLite) -> list[FoldedNorm]:
    """Give each convolution its batch norm's bias and take the norm out of the graph.

    After ``load_onnx_weights`` a norm is the identity plus a bias, frozen; even so it cost a
    memory pass forward and backward, a quarter of a training step on a CPU. Returns where the
    norms were, for ``restore_norms``.
    """
    folded: list[FoldedNorm] = []
    for seq in model.modules():
        if not isinstance(seq, torch.nn.Sequential):
            continue
        for i in range(len(seq) - 1):
            conv, bn = seq[i], seq[i + 1]
            if isinstance(conv, torch.nn.Conv2d) and isinstance(bn, torch.nn.BatchNorm2d):
                scale = bn.weight / torch.sqrt(bn.running_var + bn.eps)
                with torch.no_grad():
                    conv.weight.mul_(scale.view(-1, 1, 1, 1))
                    bias = bn.bias - bn.running_mean * scale
                conv.bias = torch.nn.Parameter(bias.detach().clone())
                seq[i + 1] = torch.nn.Identity()
                folded.append((seq, i))
    return folded


def restore_norms(folded: list[FoldedNorm]) -> None:
    """Put the folded norms back as the identity plus the convolution's bias: the checkpoint
    and the export keep the architecture's layout (``--init`` of a ``.pt`` loads it)."""
    for seq, i in folded:
        conv = seq[i]
        assert isinstance(conv, torch.nn.Conv2d) and conv.bias is not None
        bn = torch.nn.BatchNorm2d(conv.out_channels).to(conv.weight.device)
        with torch.no_grad():
            bn.bias.copy_(conv.bias)
            bn.running_var.fill_(1.0 - bn.eps)
        bn.eval()
        conv.bias = None
        seq[i + 1] = bn


def train(args: argparse.Namespace) -> dict[str, object]:
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    spec = AnchorSpec.for_input(args.input_size, args.anchor_scales)
    anchors = make_anchors(spec)
    t0 = time.monotonic()
    data = build_dataset(
        args.data_seeds or [args.seed], args.samples, spec.input_size, Path(args.cache_dir)
    )
    render_s = time.monotonic() - t0
    ds = RenderedFrames(data, anchors, args.seed, args.min_positives)
    model = SSDLite(width=args.width, spec=spec)
    frozen_norms = bool(args.init) and args.init.endswith(".onnx")
    if frozen_norms:  # continue from an exported model (more time on a busy machine)
        load_onnx_weights(model, args.init)
    elif args.init:  # or from a checkpoint of an earlier run
        model.load_state_dict(torch.load(args.init, map_location="cpu"))
    folded = fold_frozen_norms(model) if frozen_norms else []
    model = model.to(memory_format=torch.channels_last)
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
        "init": args.init,
        "min_positives": args.min_positives,
        "samples": args.samples,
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


def has_bf16_matmul(cpuinfo: Path = Path("/proc/cpuinfo")) -> bool:
    """Whether the CPU multiplies bfloat16 natively (AMX or AVX-512 BF16).

    Without it autocast emulates bfloat16 and trains about twice as slowly as float32.
    """
    try:
        flags = set(cpuinfo.read_text().split())
    except OSError:
        return False
    return bool(flags & {"amx_bf16", "avx512_bf16"})


def training_parser(
    doc: str | None, frames: tuple[str, int], epochs: int, batch: int, out: Path
) -> argparse.ArgumentParser:
    """The options both trainers share (the SSD's and its verifier's)."""
    p = argparse.ArgumentParser(
        description=doc, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(f"--{frames[0]}", type=int, default=frames[1], help="rendered training frames")
    p.add_argument("--epochs", type=int, default=epochs)
    p.add_argument("--batch", type=int, default=batch)
    p.add_argument("--lr", type=float, default=3e-3)
    p.add_argument("--threads", type=int, default=2, help="torch threads")
    bf16 = p.add_mutually_exclusive_group()
    bf16.add_argument(
        "--bf16",
        dest="bf16",
        action="store_true",
        default=has_bf16_matmul(),
        help="bfloat16 autocast (the default on a CPU with bfloat16 matrix instructions)",
    )
    bf16.add_argument("--no-bf16", dest="bf16", action="store_false", help="train in float32")
    p.add_argument("--cache-dir", default=str(CACHE_DIR))
    p.add_argument("--out", default=str(out))
    return p


def parse_positive(
    p: argparse.ArgumentParser, argv: list[str] | None, *names: str
) -> argparse.Namespace:
    args = p.parse_args(argv)
    for name in names:
        if getattr(args, name) < 1:
            p.error(f"--{name.replace('_', '-')} must be at least 1")
    return args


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
    args = parse_positive(p, argv, "samples", "epochs", "batch", "threads", "min_positives")
    if args.input_size < 128:
        p.error("--input-size must be at least 128")
    if args.hard_from is not None and args.hard_from < 0:
        p.error("--hard-from must not be negative")
    if args.hard_cap < 1.0:
        p.error("--hard-cap must be at least 1")
    try:
        AnchorSpec.for_input(args.input_size, args.anchor_scales)
    except ValueError as e:
        p.error(str(e))
    args.command = shlex.join(
        ["python", "-m", "drone_agent.vision.train", *(sys.argv[1:] if argv is None else argv)]
    )
    print(json.dumps(train(args)))


if __name__ == "__main__":
    main()
