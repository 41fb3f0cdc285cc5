"""What bounds a face on a painted sheet: photos with people, each pixel given the best a plan
could give it, looked at by MTCNN as the arm-plan study looks at a sheet.

    python benchmarks/bench_face_bound.py [--photos 40]

The photos are the arm-plan study's (docs/RESULTS.md): the first N of `natural/train` (by name) in
which MTCNN finds a face at 400 px on the longer side, min face 20 px, p > 0.5. Each is looked at
(the same MTCNN) after one of:

- ``detail D``: shrunk to D px on its longer side and enlarged back: the detail a brush of
  1/D of the sheet's width can hold at best (a 2.5 mm brush on a 200 mm sheet: D = 80);
- ``K paints``: every pixel in its nearest of K paints chosen as `paint` chooses them (gradient-
  weighted k-means) with the face boxes' pixels weighted 32 × (``face``: 4 ×);
- ``10 + F face paints``: the 10 paints (faces weighted 4 ×) and F more from the face boxes alone;
- ``dithered``: the 10 paints (faces 32 ×) with Floyd–Steinberg error diffusion, pixel by pixel.

No strokes at all: each row is an upper bound for plans of that detail or those paints.
"""

from __future__ import annotations

import argparse

import cv2
import numpy as np
import torch
from bench_arm_plan import DETECTOR, people

from brushbot.core.image_io import load_image
from brushbot.core.painting import PaletteColor
from brushbot.core.palette import kmeans, nearest, photo_paints, to_lab
from brushbot.perception.mtcnn import MTCNN
from brushbot.planners.focus import face_boxes, face_map


def quantised(img: np.ndarray, paints: list[PaletteColor]) -> np.ndarray:
    rgb = np.array([p.rgb for p in paints])
    return rgb[nearest(img.reshape(-1, 3), paints)].reshape(img.shape).astype(np.float32)


def with_face_paints(img: np.ndarray, faces: np.ndarray, extra: int) -> list[PaletteColor]:
    """The 10 paints, and ``extra`` more by k-means over the face boxes' pixels alone."""
    paints = photo_paints(img, 10, focus=1 + 4 * faces)
    pixels = img.reshape(-1, 3)[faces.reshape(-1) > 0.5].astype(np.float32)
    if len(pixels) < 4 * extra:
        return paints
    centres, _ = kmeans(pixels, extra, 0)
    lab = to_lab(centres)
    return paints + [PaletteColor(rgb=tuple(float(v) for v in c), share=0.0, lab=tuple(float(v) for v in lab[i]))
                     for i, c in enumerate(centres)]


def detail(img: np.ndarray, d: int) -> np.ndarray:
    h, w = img.shape[:2]
    f = d / max(h, w)
    small = cv2.resize(img, None, fx=f, fy=f, interpolation=cv2.INTER_AREA)
    return cv2.resize(small, (w, h), interpolation=cv2.INTER_LINEAR)


def dithered(img: np.ndarray, rgb: np.ndarray) -> np.ndarray:
    """Floyd–Steinberg: each pixel's error carried to the pixels not yet given a paint."""
    h, w, _ = img.shape
    a, out = img.astype(np.float64).copy(), np.zeros((h, w, 3))
    for y in range(h):
        for x in range(w):
            old = a[y, x]
            new = rgb[((rgb - old) ** 2).sum(1).argmin()]
            out[y, x], e = new, old - new
            if x + 1 < w:
                a[y, x + 1] += e * 7 / 16
            if y + 1 < h:
                if x > 0:
                    a[y + 1, x - 1] += e * 3 / 16
                a[y + 1, x] += e * 5 / 16
                if x + 1 < w:
                    a[y + 1, x + 1] += e / 16
    return out.astype(np.float32)


def variants(img: np.ndarray, faces: np.ndarray) -> dict[str, np.ndarray]:
    out = {f"detail {d}": detail(img, d) for d in (80, 120, 160, 240, 320)}
    out["10 paints, face 4x"] = quantised(img, photo_paints(img, 10, focus=1 + 4 * faces))
    for k in (10, 16, 32):
        out[f"{k} paints"] = quantised(img, photo_paints(img, k, focus=1 + 32 * faces))
    for extra in (4, 6):
        out[f"10 + {extra} face paints"] = quantised(img, with_face_paints(img, faces, extra))
    out["10 paints, dithered"] = dithered(img, np.array([p.rgb for p in photo_paints(img, 10, focus=1 + 32 * faces)]))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--photos", type=int, default=40)
    args = ap.parse_args()
    torch.set_num_threads(1)
    detector = MTCNN(DETECTOR)
    found: dict[str, int] = {}
    paths = people(args.photos, detector)
    for path in paths:
        img = load_image(path)
        h, w = img.shape[:2]
        s = DETECTOR.image_size / max(h, w)
        img = cv2.resize(img, (round(w * s), round(h * s)), interpolation=cv2.INTER_AREA).astype(np.float32)
        faces = face_map(img.shape[:2], face_boxes(img))
        for name, x in variants(img, faces).items():
            hit = int(detector.face_probs(np.clip(x, 0, 1))[0] > DETECTOR.threshold)
            found[name] = found.get(name, 0) + hit
        print(path.name, flush=True)
    print(f"\n| bound ({len(paths)} photos with people) | sheets with a face (MTCNN) |\n|---|---|")
    for name, n in found.items():
        print(f"| {name} | {n} ({n / len(paths):.0%}) |")


if __name__ == "__main__":
    main()
