"""The proxy real-photo set: printed H pads composited into real photographs.

    python -m drone_agent.vision.lab.realset.compose --photos drone_agent/vision/lab/realset/px4_photos \
        --out drone_agent/vision/lab/realset/px4_pads --seed 0

For every photograph (phone and camera photos of workbenches, floors, lawns and
clutter; ``PROVENANCE.md``) it writes the photo itself as a frame without a pad
(``neg_<stem>.jpg``, an empty label) and the photo with one printed pad laid into
it (``pad_<stem>.jpg``), labelled by the whole sheet's box, as a person labels a
photo. The pad is drawn in designs the renderer does not use (font H's with
serifs, block H's of other proportions, rings, sheets of other colours), seen by a
pinhole camera from 15–55° off its normal and any turn, 20–60 % of the photo's
short side. What the photo shows is measured on the photo itself and applied to
the sheet, so that the pad does not look pasted on: the light falling where the
pad lies (the photo's luminance, low-passed), the white balance (its grey-world
cast), its noise (the median absolute high-pass residual) and its sharpness (a
blur as large as the photo's own edge spread), plus the glare, shadow, motion
blur and JPEG a real photo of a sheet has. The frames are reproducible from the
photos and the seed.
"""

from __future__ import annotations

import argparse
import math
import os
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from drone_agent.vision.lab.progress import Progress

SHEET_PX = 400  # the pad is drawn at this size, then warped
FONTS = (
    cv2.FONT_HERSHEY_SIMPLEX,
    cv2.FONT_HERSHEY_DUPLEX,
    cv2.FONT_HERSHEY_TRIPLEX,
    cv2.FONT_HERSHEY_COMPLEX,
)
# Sheet / ink colours (BGR): paper and toner, a painted tarp, coloured card.
GROUNDS = (
    (236, 238, 240),
    (40, 40, 42),
    (150, 80, 30),
    (40, 40, 170),
    (60, 130, 50),
    (20, 140, 230),
)


@dataclass(frozen=True)
class Photometry:
    """What a photo's own pixels say about its light, colour, noise and sharpness."""

    light: np.ndarray  # (H, W) float32, relative illumination (1 = the photo's bright surfaces)
    white: float  # the luminance of a white surface in the photo
    cast: np.ndarray  # (3,) BGR gains of the grey-world colour cast
    noise: float  # sensor noise, grey levels (sigma)
    blur: float  # edge spread, px (sigma)


def measure(photo: np.ndarray) -> Photometry:
    gray = cv2.cvtColor(photo, cv2.COLOR_BGR2GRAY).astype(np.float32)
    h, w = gray.shape
    low = cv2.GaussianBlur(gray, (0, 0), 0.04 * min(h, w))
    white = float(np.percentile(low, 97))
    light = np.clip(low / max(white, 1.0), 0.25, 1.15)
    mean = photo.reshape(-1, 3).mean(axis=0)
    cast = np.clip(mean / max(float(mean.mean()), 1.0), 0.75, 1.3) ** 0.5
    residual = gray - cv2.GaussianBlur(gray, (0, 0), 1.0)
    noise = float(1.4826 * np.median(np.abs(residual)))
    # Edge spread: the ratio of the gradient energy at full and half resolution. A sharp photo
    # keeps most of it at full resolution; a soft one has little to lose by halving.
    g1 = float(np.mean(np.abs(cv2.Laplacian(gray, cv2.CV_32F))))
    half = cv2.resize(gray, (w // 2, h // 2), interpolation=cv2.INTER_AREA)
    g2 = float(np.mean(np.abs(cv2.Laplacian(half, cv2.CV_32F))))
    blur = float(np.clip(1.6 * g2 / max(g1, 1e-3) - 1.2, 0.3, 2.0))
    return Photometry(light.astype(np.float32), white, cast.astype(np.float32), noise, blur)


def draw_pad(rng: np.random.Generator) -> np.ndarray:
    """A square printed pad, BGR uint8, ``SHEET_PX`` wide: an H in one of several designs."""
    s = SHEET_PX
    g = rng.integers(len(GROUNDS))
    ground = np.array(GROUNDS[g], np.float64)
    dark_ground = ground.mean() < 128
    ink = np.array((235, 235, 235) if dark_ground else (30, 30, 32), np.float64)
    if not dark_ground and rng.random() < 0.3:  # coloured ink on paper
        ink = np.array(GROUNDS[rng.integers(2, len(GROUNDS))], np.float64) * 0.8
    pad = np.empty((s, s, 3), np.uint8)
    pad[:] = ground.astype(np.uint8)
    ink_c = tuple(int(v) for v in ink)
    c = s // 2
    if rng.random() < 0.4:  # a ring or a square frame around the H
        t = int(s * rng.uniform(0.03, 0.06))
        if rng.random() < 0.6:
            cv2.circle(pad, (c, c), int(s * 0.44), ink_c, t, cv2.LINE_AA)
        else:
            m = int(s * 0.07)
            cv2.rectangle(pad, (m, m), (s - m, s - m), ink_c, t, cv2.LINE_AA)
    height = s * rng.uniform(0.42, 0.6)
    if rng.random() < 0.45:  # a letter H of a font: serifs, thin or heavy strokes
        font = FONTS[rng.integers(len(FONTS))]
        thick = int(rng.integers(8, 22))
        (tw, th), _ = cv2.getTextSize("H", font, 1.0, thick)
        scale = height / th
        thick = max(2, int(thick * scale / 3))
        (tw, th), base = cv2.getTextSize("H", font, scale, thick)
        cv2.putText(pad, "H", (c - tw // 2, c + th // 2), font, scale, ink_c, thick, cv2.LINE_AA)
    else:  # a block H of varied proportions
        width = height * rng.uniform(0.55, 0.85)
        stroke = height * rng.uniform(0.14, 0.24)
        bar = height * rng.uniform(0.12, 0.2)
        x0, y0 = c - width / 2, c - height / 2
        rects = (
            (x0, y0, x0 + stroke, y0 + height),
            (x0 + width - stroke, y0, x0 + width, y0 + height),
            (x0, c - bar / 2, x0 + width, c + bar / 2),
        )
        for a, b, e, f in rects:
            cv2.rectangle(pad, (int(a), int(b)), (int(e), int(f)), ink_c, -1, cv2.LINE_AA)
    return pad


@dataclass(frozen=True)
class Pose:
    """How a sheet is seen: degrees off its normal, and its extent as a fraction of the photo's
    short side. The default is a phone photo of a pad on the floor (the validation proxy)."""

    tilt_deg: tuple[float, float] = (15.0, 55.0)
    extent: tuple[float, float] = (0.2, 0.6)


def _corners(rng: np.random.Generator, w: int, h: int, pose: Pose) -> np.ndarray:
    """The sheet's corners in the photo: a pinhole view from ``pose.tilt_deg`` off its normal."""
    f = 0.9 * w
    tilt = math.radians(rng.uniform(*pose.tilt_deg))
    axis = rng.uniform(0.0, 2 * math.pi)
    yaw = rng.uniform(0.0, 2 * math.pi)
    rz = cv2.Rodrigues(np.array([0.0, 0.0, yaw]))[0]
    rt = cv2.Rodrigues(tilt * np.array([math.cos(axis), math.sin(axis), 0.0]))[0]
    sheet = np.array([[-0.5, -0.5, 0], [0.5, -0.5, 0], [0.5, 0.5, 0], [-0.5, 0.5, 0]], float)
    # A 0.5-1 m pad from 1-2 m: the sheet's side is a third to two thirds of its distance.
    pts = sheet @ (rt @ rz).T + (0.0, 0.0, rng.uniform(1.5, 3.0))
    uv = f * pts[:, :2] / pts[:, 2:]
    span = np.ptp(uv, axis=0).max()
    uv *= rng.uniform(*pose.extent) * min(w, h) / span
    lo, hi = uv.min(axis=0), uv.max(axis=0)
    room = np.array([w, h]) - (hi - lo) - 8
    return uv - lo + 4 + rng.uniform(0, 1, 2) * np.maximum(room, 0)


def composite(photo: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """The photo with one printed pad in it, and the sheet's box (x0, y0, x1, y1) px."""
    image, corners = lay_in(photo, draw_pad(rng), rng, Pose())
    return image, np.concatenate([corners.min(axis=0), corners.max(axis=0)])


def lay_in(
    photo: np.ndarray, sheet: np.ndarray, rng: np.random.Generator, pose: Pose
) -> tuple[np.ndarray, np.ndarray]:
    """The photo with a square sheet (BGR, or BGRA where only its opaque part is printed) laid
    into it under the photo's own light, and the sheet's corners in the photo (4, 2) px."""
    h, w = photo.shape[:2]
    m = measure(photo)
    if sheet.shape[:2] != (SHEET_PX, SHEET_PX):
        sheet = cv2.resize(sheet, (SHEET_PX, SHEET_PX), interpolation=cv2.INTER_AREA)
    pad = sheet[..., :3].astype(np.float32) / 255.0
    ink = (
        sheet[..., 3].astype(np.float32) / 255.0
        if sheet.shape[2] == 4
        else np.ones((SHEET_PX, SHEET_PX), np.float32)
    )
    s = SHEET_PX
    if rng.random() < 0.3:  # glare: a soft specular spot on the sheet
        yy, xx = np.mgrid[0:s, 0:s].astype(np.float32)
        cx, cy, r = rng.uniform(0, s), rng.uniform(0, s), rng.uniform(0.15, 0.4) * s
        spot = np.exp(-((xx - cx) ** 2 + (yy - cy) ** 2) / (2 * r * r))
        pad = pad + (rng.uniform(0.3, 0.8) * spot)[..., None]
    if rng.random() < 0.3:  # a shadow edge across the sheet (a chair, a person, the drone)
        a, b = rng.uniform(0, s, 2)
        mask: np.ndarray = np.zeros((s, s), np.float32)
        cv2.fillPoly(mask, [np.array([[0, a], [s, b], [s, s], [0, s]], np.int32)], 1.0)
        mask = cv2.GaussianBlur(mask, (0, 0), s * 0.02)
        pad = pad * (1.0 - rng.uniform(0.3, 0.6) * mask)[..., None]
    corners = _corners(rng, w, h, pose).astype(np.float32)
    src = np.array([[0, 0], [s, 0], [s, s], [0, s]], np.float32)
    hom = cv2.getPerspectiveTransform(src, corners)
    warped = cv2.warpPerspective(pad, hom, (w, h), flags=cv2.INTER_AREA)
    alpha = cv2.warpPerspective(ink, hom, (w, h), flags=cv2.INTER_LINEAR)
    sigma = m.blur * rng.uniform(0.8, 1.3)
    warped = cv2.GaussianBlur(warped, (0, 0), sigma)
    alpha = cv2.GaussianBlur(alpha, (0, 0), sigma)[..., None]
    lit = warped * m.cast * (m.white * m.light[..., None])
    lit = lit + rng.normal(0.0, m.noise, lit.shape).astype(np.float32)
    out = photo.astype(np.float32) * (1 - alpha) + lit * alpha
    if rng.random() < 0.25:  # the phone moved: motion blur over the whole frame
        k = int(rng.integers(3, 10))
        line = np.zeros((k, k), np.float32)
        line[k // 2, :] = 1.0 / k
        rot = cv2.getRotationMatrix2D((k / 2 - 0.5, k / 2 - 0.5), rng.uniform(0, 180), 1.0)
        kernel = cv2.warpAffine(line, rot, (k, k))
        out = cv2.filter2D(out, -1, np.asarray(kernel / max(float(kernel.sum()), 1e-6), np.float32))
    return np.clip(out, 0, 255).astype(np.uint8), corners


def _jpeg(image: np.ndarray, quality: int) -> bytes:
    ok, buf = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise ValueError("JPEG encoding failed")
    return buf.tobytes()


def build(photos: Path, out: Path, seed: int) -> int:
    """Write the frames with and without a pad for every photo; returns how many photos."""
    paths = sorted(p for p in photos.iterdir() if p.suffix.lower() in (".jpg", ".jpeg", ".png"))
    if not paths:
        raise ValueError(f"no photos in {photos}")
    (out / "images").mkdir(parents=True, exist_ok=True)
    (out / "labels").mkdir(parents=True, exist_ok=True)
    with Progress(len(paths), "compose") as bar:
        for i, p in enumerate(paths):
            photo = cv2.imread(str(p), cv2.IMREAD_COLOR)
            if photo is None:
                raise ValueError(f"cannot read {p}")
            rng = np.random.default_rng([seed, i])
            h, w = photo.shape[:2]
            # The photo itself, linked rather than copied (the set stays half the size).
            neg = out / "images" / f"neg_{p.stem}.jpg"
            neg.unlink(missing_ok=True)
            neg.symlink_to(os.path.relpath(p, neg.parent))
            (out / "labels" / f"neg_{p.stem}.txt").write_text("")
            image, (x0, y0, x1, y1) = composite(photo, rng)
            jpeg = _jpeg(image, int(rng.integers(60, 93)))
            (out / "images" / f"pad_{p.stem}.jpg").write_bytes(jpeg)
            (out / "labels" / f"pad_{p.stem}.txt").write_text(
                f"0 {(x0 + x1) / 2 / w:.6f} {(y0 + y1) / 2 / h:.6f} "
                f"{(x1 - x0) / w:.6f} {(y1 - y0) / h:.6f}\n"
            )
            bar.update()
    return len(paths)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--photos", type=Path, required=True, help="folder of real photographs")
    p.add_argument("--out", type=Path, required=True, help="folder for images/ and labels/")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    n = build(args.photos, args.out, args.seed)
    print(f"{n} photos: {n} frames without a pad, {n} with one, in {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
