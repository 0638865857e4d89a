"""Quantize the verifier to int8 for the mission computer: what the detector runs.

    python -m drone_agent.vision.lab.quantize                # models/h_verifier.onnx -> h_verifier_int8.onnx

``train_verifier`` calls this after its export, so the two never disagree; run it
alone to quantize another float verifier (``--verifier``). Static quantization
(onnxruntime): int8 weights per channel, uint8 activations whose ranges come from
the crops of the SSD's proposals on ``--frames`` training frames (the ``train``
split, the verifier's own pools), the last layer left in float so that the score
the threshold reads is not rounded. Needs the ``train`` extra (``onnx``); the
quantized model runs on plain onnxruntime.

Weights have 7 bits (``reduce_range``): without VNNI (AVX2, AVX-512 before
Cascade Lake) the CPU's u8 × s8 multiply-add saturates at 16 bits, which moved the
verifier's logits by 0.5 on average (held-out seed 0: recall at the operating point
0.784 -> 0.741, AP 0.941 -> 0.934); with 7 bits the error is 0.15 and the figures stay.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import onnxruntime as ort
from onnxruntime.quantization import (
    CalibrationDataReader,
    CalibrationMethod,
    QuantFormat,
    QuantType,
    quantize_static,
)
from onnxruntime.quantization.shape_inference import quant_pre_process

from drone_agent.vision.detectors.ssd import DEFAULT_MODEL_PATH, SsdDetector
from drone_agent.vision.fisheye import CameraCalibration
from drone_agent.vision.lab.dataset import SceneSampler
from drone_agent.vision.lab.progress import Progress
from drone_agent.vision.verifier import FLOAT_VERIFIER_PATH, as_blob, crops, int8_path

FLOAT_HEAD = "/head/Gemm"  # train_verifier's VerifierNet.head, as torch.onnx names it
CALIBRATION_FRAMES = 300  # 6 000 crops, what the committed int8 model was calibrated on


class _Crops(CalibrationDataReader):
    def __init__(self, batches: list[np.ndarray]) -> None:
        self._it: Iterator[np.ndarray] = iter(batches)

    def get_next(self) -> dict[str, np.ndarray] | None:
        batch = next(self._it, None)
        return None if batch is None else {"crops": batch}


def calibration_crops(source: Path, frames: int, seed: int, ssd_path: Path) -> list[np.ndarray]:
    """The verifier's input on ``frames`` training frames: one blob of crops per frame."""
    sampler = SceneSampler(CameraCalibration.load(), seed=seed + 1, split="train")
    ssd = SsdDetector(ssd_path, threads=1, refine=False, verifier_path=source)
    assert ssd.verifier is not None
    batches = []
    with Progress(frames, "calibration crops") as bar:
        for i in range(frames):
            image = sampler.sample(i).image
            boxes, _, _ = ssd.proposals(image, ssd.verifier.proposal_threshold, ssd.verify_top)
            if len(boxes):
                batches.append(as_blob(crops(image, boxes)))
            bar.update()
    return batches


def quantize_verifier(
    source: Path,
    out: Path | None = None,
    frames: int = CALIBRATION_FRAMES,
    seed: int = 0,
    ssd_path: Path = DEFAULT_MODEL_PATH,
) -> dict[str, object]:
    """Write the int8 copy of ``source`` (default ``int8_path(source)``) and its JSON."""
    out = out or int8_path(source)
    t0 = time.monotonic()
    batches = calibration_crops(source, frames, seed, ssd_path)
    prepared = out.with_name(out.stem + "-prepared.onnx")
    try:
        quant_pre_process(str(source), str(prepared))
        quantize_static(
            str(prepared),
            str(out),
            _Crops(batches),
            quant_format=QuantFormat.QOperator,
            activation_type=QuantType.QUInt8,
            weight_type=QuantType.QInt8,
            per_channel=True,
            reduce_range=True,
            calibrate_method=CalibrationMethod.MinMax,
            nodes_to_exclude=[FLOAT_HEAD],
        )
    finally:
        prepared.unlink(missing_ok=True)
    meta = json.loads(source.with_suffix(".json").read_text())
    meta["quantized"] = {
        "from": source.name,
        "from_sha256": hashlib.sha256(source.read_bytes()).hexdigest(),
        "weights": "int8 per channel, 7 bits (reduce_range)",
        "activations": "uint8, MinMax",
        "float": [FLOAT_HEAD],
        "calibration_frames": frames,
        "calibration_seed": seed + 1,
        "calibration_crops": int(sum(len(b) for b in batches)),
        "ssd": ssd_path.name,
        "onnxruntime": ort.__version__,
        "minutes": round((time.monotonic() - t0) / 60, 1),
    }
    out.with_suffix(".json").write_text(json.dumps(meta, indent=2) + "\n")
    return meta


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--verifier", type=Path, default=FLOAT_VERIFIER_PATH, help="float ONNX model")
    p.add_argument("--out", type=Path, default=None, help="default: <verifier>_int8.onnx")
    p.add_argument(
        "--frames", type=int, default=CALIBRATION_FRAMES, help="training frames to calibrate on"
    )
    p.add_argument("--seed", type=int, default=0, help="the verifier's training seed")
    p.add_argument("--ssd", type=Path, default=DEFAULT_MODEL_PATH, help="the proposals' SSD")
    args = p.parse_args(argv)
    if args.frames < 1:
        p.error("--frames must be at least 1")
    if not args.verifier.exists():
        p.error(f"no such model: {args.verifier}")
    meta = quantize_verifier(args.verifier, args.out, args.frames, args.seed, args.ssd)
    print(json.dumps(meta["quantized"]))


if __name__ == "__main__":
    main()
