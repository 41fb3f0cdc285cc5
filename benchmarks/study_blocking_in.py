"""The blocking-in study (docs/RESULTS.md, "Blocking-in study"): the default planner with and
without its blocking-in phase, paired on the same faces.

    python benchmarks/study_blocking_in.py paint --faces ../shared/data/faces/val --images 200 -o study/blocking.npz
    python benchmarks/study_blocking_in.py analyse study/blocking.npz

Both planners are `brushbot paint --tiles 1 -k 0` at 128² (greedy, cm-l1, the ImageNet mask), 200
strokes; ``without`` is the same planner with ``BlockIn(strokes=0)``. Each painting is replayed
every 5 strokes and scored as in the content-mask study (``study_content_mask.score``): MTCNN
face found (p > 0.5, cumulative), MSE, Haar at 30/50/200. ``--time`` also times one 200-stroke
painting of each (one image, one thread, best of 3).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch
from study_analysis import NEVER, boot_ci, first_detection, mcnemar
from study_content_mask import HAAR_AT, face_boxes, score

from brushbot.core.brush import Brush
from brushbot.core.image_folder import list_images
from brushbot.evaluate.images import load_targets
from brushbot.perception.content_mask import content_masks
from brushbot.planners.greedy.block_in import BlockIn
from brushbot.planners.registry import make_planner

PLANNERS = ("without", "blocking")
#: The search planner's cm-l1 on the first 200 `faces/val`, the content-mask study's figure
#: (docs/RESULTS.md): faces found by 50 strokes, 55 of 200.
SEARCH_BY_50 = (55, 200)


def planner(name: str):  # noqa: ANN201 - a GreedyPlanner
    base = make_planner("greedy", reward="cm-l1")
    return replace(base, blocking=BlockIn(strokes=0)) if name == "without" else base


def paint(args: argparse.Namespace) -> None:
    torch.set_num_threads(1)
    paths = list_images(args.faces, args.images)
    targets = load_targets(paths, 128)
    _, boxes = face_boxes(targets)
    masks = content_masks(targets)
    out: dict[str, np.ndarray] = {"names": np.array([p.name for p in paths])}
    for name in PLANNERS:
        for key, value in score(planner(name), targets, masks, boxes, args.batch).items():
            out[f"{name}.{key}"] = value
    if args.time:
        one, m = targets[:1], masks[:1]
        for name in PLANNERS:
            p = planner(name)
            best = min(_timed(p, one, m) for _ in range(3))
            out[f"{name}.seconds"] = np.array(best)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_suffix(".tmp.npz")
    np.savez(tmp, **out)
    tmp.replace(args.out)


def _timed(p, target: torch.Tensor, mask: torch.Tensor) -> float:  # noqa: ANN001
    t0 = time.perf_counter()
    p.plan(target, 200, Brush(), masks=mask)
    return time.perf_counter() - t0


def analyse(path: Path) -> None:
    r = dict(np.load(path))
    steps = r["without.steps"]
    first = {k: first_detection(r[f"{k}.found"], steps) for k in PLANNERS}
    n = len(first["without"])
    from scipy import stats

    a, b = first["without"], first["blocking"]
    w = stats.wilcoxon(b, a).pvalue if np.any(a != b) else 1.0
    print(f"n = {n} faces; first detection at {NEVER} = none within 200 strokes\n")
    print("| planner | median strokes to 1st detection [95 % CI] | found by 30 | found by 50 | Haar by 30 / 50 "
          "| MSE@30 | MSE@50 | MSE@200 |")
    print("|---|---|---|---|---|---|---|---|")
    for k in PLANNERS:
        f = r[f"{k}.found"]
        lo, hi = boot_ci(first[k])
        haar = r[f"{k}.haar"] > 0.5
        mse = r[f"{k}.mse"]
        at = {s: list(steps).index(s) for s in (30, 50, 200)}
        print(f"| {k} | {np.median(first[k]):g} [{lo:g}, {hi:g}] | {f[:, at[30]].mean():.1%} | "
              f"{f[:, at[50]].mean():.1%} | {haar[:, HAAR_AT.index(30)].mean():.1%} / "
              f"{haar[:, HAAR_AT.index(50)].mean():.1%} | {mse[:, at[30]].mean():.4f} | {mse[:, at[50]].mean():.4f} "
              f"| {mse[:, at[200]].mean():.5f} |")
    at50 = list(steps).index(50)
    fa, fb = r["without.found"][:, at50], r["blocking.found"][:, at50]
    ratio = r["blocking.mse"][:, -1] / r["without.mse"][:, -1]
    lo, hi = boot_ci(ratio, np.mean)
    med_ratio = np.median(b) / np.median(a)
    print(f"\nmedian first detection: {med_ratio:.2f}x (Wilcoxon signed-rank p = {w:.2g}); found by 50: "
          f"{fb.sum()} against {fa.sum()} (McNemar p = {mcnemar(fa, fb):.2g}); the search planner's cm-l1 "
          f"{SEARCH_BY_50[0]} of {SEARCH_BY_50[1]}")
    print(f"MSE@200 blocking / without: {ratio.mean():.3f} [{lo:.3f}, {hi:.3f}] (mean of per-face ratios)")
    if "blocking.seconds" in r:
        print(f"200 strokes at 128², one image, one thread: without {float(r['without.seconds']):.3f} s, "
              f"blocking {float(r['blocking.seconds']):.3f} s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("paint")
    p.add_argument("--faces", type=Path, required=True)
    p.add_argument("--images", type=int, default=200)
    p.add_argument("--batch", type=int, default=50)
    p.add_argument("--time", action="store_true", help="also time one painting of each planner")
    p.add_argument("-o", "--out", type=Path, required=True)
    a = sub.add_parser("analyse")
    a.add_argument("results", type=Path)
    args = ap.parse_args()
    if args.cmd == "paint":
        paint(args)
    else:
        analyse(args.results)


if __name__ == "__main__":
    main()
