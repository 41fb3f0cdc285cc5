"""Benchmarks for the perception and evaluate layers (numbers quoted in weights/*.md and docs).

    python benchmarks/bench_evaluate.py                  # speed only (no data needed)
    python benchmarks/bench_evaluate.py --data ../shared/data --scoring 200

- content masks: a batch of 64 faces at 128², float32 and bfloat16 (how face-focused the mask is:
  benchmarks/bench_mask_focus.py);
- MTCNN / Haar detection rates on faces/val and natural/train (with --data), and throughput;
- evaluate's scoring cost (everything but the planner) for N images × 750 strokes with a
  random-stroke planner, extrapolated to the issue's 200 images × 5 policies.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch

from brushbot.core.brush import Brush
from brushbot.core.image_folder import list_images
from brushbot.core.image_io import load_image
from brushbot.evaluate.images import load_targets
from brushbot.evaluate.runner import EvalConfig, evaluate
from brushbot.perception.content_mask import bf16_is_native, content_masks
from brushbot.perception.haar import HaarFaceDetector
from brushbot.perception.mtcnn import MTCNN
from brushbot.planners.base import Plan
from brushbot.render.raster import blank, composite

EXAMPLES = Path(__file__).parents[1] / "examples"


class RandomPlanner:
    """Random short strokes coloured from the target: a stand-in that costs nothing to plan."""

    name = "random"

    def plan(self, targets, strokes, brush, *, masks=None, canvas=None, progress=None):
        g = torch.Generator().manual_seed(0)
        b, _, h, w = targets.shape
        p0 = torch.rand(b, strokes, 1, 2, generator=g)
        ctrl = (p0 + (torch.rand(b, strokes, 3, 2, generator=g) - 0.5) * 0.25).clamp(0, 1)
        ij = (p0[:, :, 0] * (w - 1)).long()
        rgb = torch.stack([targets[i, :, ij[i, :, 1], ij[i, :, 0]].T for i in range(b)])
        return Plan(ctrl, rgb, composite(blank(b, h, w), ctrl, rgb, brush))


def timed(fn, *args, repeat: int = 2):
    fn(*args)
    best, out = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn(*args)
        best = min(best, time.perf_counter() - t)
    return best, out


def bench_masks(faces: torch.Tensor) -> None:
    for prec in ("float32", "bfloat16") if bf16_is_native() else ("float32",):
        dt, _ = timed(content_masks, faces, prec)
        print(f"content_masks 64×128² {prec:9s}: {dt:.2f} s ({dt / len(faces) * 1000:.0f} ms/image)")


def bench_detectors(data: Path | None, faces: torch.Tensor) -> None:
    mtcnn, haar = MTCNN(), HaarFaceDetector()
    dt, _ = timed(mtcnn.face_probs, faces)
    print(f"MTCNN face_probs 64×128² photos: {dt:.2f} s ({dt / len(faces) * 1000:.1f} ms/image)")
    if data is None:
        return
    for sub in ("faces/val", "natural/train"):
        paths = list_images(data / sub)
        images = [load_image(p) for p in paths]
        t = time.perf_counter()
        by_shape: dict[tuple, list[int]] = {}
        for i, im in enumerate(images):
            by_shape.setdefault(im.shape, []).append(i)
        p = np.zeros(len(images))
        for idx in by_shape.values():
            for lo in range(0, len(idx), 64):
                sel = idx[lo : lo + 64]
                p[sel] = mtcnn.face_probs(np.stack([images[i] for i in sel]))
        dt = time.perf_counter() - t
        h = np.concatenate([haar.face_probs(im) for im in images])
        print(f"{sub:14s} n={len(images):5d}  MTCNN p>0.5: {np.mean(p > 0.5):6.1%} "
              f"(p>0.7 {np.mean(p > 0.7):.1%})  Haar: {np.mean(h > 0):6.1%}   "
              f"MTCNN {dt / len(images) * 1000:.1f} ms/image")


def bench_scoring(data: Path | None, n: int) -> None:
    if data is not None:
        targets = load_targets(list_images(data / "faces/val", n), 128)
    else:
        one = load_targets([EXAMPLES / "grace_hopper.jpg"], 128)
        targets = one.expand(n, -1, -1, -1).contiguous()
    t = time.perf_counter()
    res = evaluate({"random": RandomPlanner()}, targets, [str(i) for i in range(n)],
                   EvalConfig(strokes=750, batch=50, grid_samples=4, brush=Brush()))
    dt = time.perf_counter() - t
    scoring = dt - res.paint_seconds["random"]
    print(f"evaluate, {n} images × 750 strokes × {len(res.steps)} checkpoints: {dt:.1f} s, of which "
          f"scoring {scoring:.1f} s (random planner {res.paint_seconds['random']:.1f} s) → scoring "
          f"200 images × 5 policies ≈ {scoring / n * 200 * 5 / 60:.1f} min, plus the policies' painting")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", type=Path, default=None, help="../shared/data (for detection rates)")
    ap.add_argument("--scoring", type=int, default=20, help="images for the scoring benchmark (0 = skip)")
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    print(f"torch threads: {torch.get_num_threads()}, native bf16: {bf16_is_native()}")
    if args.data is not None:
        faces = load_targets(list_images(args.data / "faces/val", 64), 128)
    else:
        faces = load_targets([EXAMPLES / "grace_hopper.jpg"], 128).expand(64, -1, -1, -1).contiguous()
    bench_masks(faces)
    bench_detectors(args.data, faces)
    if args.scoring:
        bench_scoring(args.data, args.scoring)


if __name__ == "__main__":
    main()
