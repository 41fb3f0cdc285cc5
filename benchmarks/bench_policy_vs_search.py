"""The greedy planner and the bundled policies against the search planner, side by side in one
run: MSE at 200 strokes on 128² validation faces (no tiling) and painting time per image.

Targets: MSE ≤ 1.10 × the search planner's, and ≥ 50 × faster, one painting at a time.
Run: `python benchmarks/bench_policy_vs_search.py --faces ../shared/data/faces/val --images 8
--search-single 4` (`--search-single` times the search one image at a time too).
`--samples 1 4` adds rows for the policy planner keeping the best of 4 paintings of each bundle;
`--policies` and `--search` pick the rows (the search planner is run once per reward, all images
in one batch).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import torch

from brushbot.core.brush import Brush
from brushbot.learning.data import load_folder
from brushbot.objectives.losses import mse
from brushbot.planners.bundles import BundleSettings
from brushbot.planners.greedy.planner import GreedyPlanner
from brushbot.planners.policy import BUNDLED, PolicyPlanner
from brushbot.planners.search import SearchPlanner


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--faces", type=Path, required=True)
    ap.add_argument("--images", type=int, default=8)
    ap.add_argument("--strokes", type=int, default=200)
    ap.add_argument("--samples", type=int, nargs="+", default=[1])
    ap.add_argument("--policies", nargs="*", default=list(BUNDLED))
    ap.add_argument("--greedy", nargs="*", default=["cm-l1", "l2"], help="rewards of greedy planner rows")
    ap.add_argument("--search", nargs="+", default=["l2", "cm-l1"])
    ap.add_argument("--search-single", type=int, default=0, metavar="N",
                    help="also time the first search reward one image at a time on the first N images")
    args = ap.parse_args()
    targets = load_folder(args.faces, 128, limit=args.images).float() / 255
    from brushbot.perception.content_mask import content_masks

    masks = content_masks(targets)
    rows = []
    for reward in args.greedy:
        greedy = GreedyPlanner(reward)
        use = greedy.uses_mask
        greedy.plan(targets[:1], 10, Brush(), masks=masks[:1] if use else None)  # warm-up, not timed
        t = time.perf_counter()
        per = [greedy.plan(targets[i : i + 1], args.strokes, Brush(), masks=masks[i : i + 1] if use else None).canvas
               for i in range(len(targets))]
        rows.append((f"greedy {reward}, one image at a time", float(mse(torch.cat(per), targets).mean()),
                     (time.perf_counter() - t) / len(targets)))
    for name in args.policies:
        for k in args.samples:
            planner = PolicyPlanner.from_name(name, BundleSettings(samples=k))
            use = planner.policy.spec.use_mask
            planner.plan(targets[:1], 10, Brush(), masks=masks[:1] if use else None)  # warm-up, not timed
            t = time.perf_counter()
            per = [planner.plan(targets[i : i + 1], args.strokes, Brush(),
                                masks=masks[i : i + 1] if use else None).canvas for i in range(len(targets))]
            seconds = (time.perf_counter() - t) / len(targets)
            label = f"policy {name}" + (f", best of {k}" if k > 1 else "")
            rows.append((label + ", one image at a time", float(mse(torch.cat(per), targets).mean()), seconds))
            t = time.perf_counter()  # the same images as one batch, as the search planner runs them
            batch = planner.plan(targets, args.strokes, Brush(), masks=masks if use else None).canvas
            rows.append((label + ", batch of all images", float(mse(batch, targets).mean()),
                         (time.perf_counter() - t) / len(targets)))
    searched = {}
    for loss in args.search:
        t = time.perf_counter()
        plan = SearchPlanner(loss=loss).plan(targets, args.strokes, Brush(), masks=masks)
        searched[loss] = (float(mse(plan.canvas, targets).mean()), (time.perf_counter() - t) / len(targets))
        rows.append((f"search {loss} (batch of all images)", *searched[loss]))
    if args.search_single:
        loss = args.search[0]
        n = min(args.search_single, len(targets))
        t = time.perf_counter()
        for i in range(n):
            SearchPlanner(loss=loss).plan(targets[i : i + 1], args.strokes, Brush(), masks=masks[i : i + 1])
        rows.append((f"search {loss}, one image at a time (first {n})", float("nan"),
                     (time.perf_counter() - t) / n))
    search_mse, search_s = searched[args.search[0]]
    print(f"torch threads: {torch.get_num_threads()}; {len(targets)} images from {args.faces}, "
          f"{args.strokes} strokes, 128², no tiling")
    print(f"ratios against search {args.search[0]}")
    single = [s for name, _, s in rows if "one image at a time (first" in name]
    print(f"{'planner':52s} {'MSE':>8s} {'× search':>9s} {'s/image':>9s} {'speed-up':>9s}"
          + (f" {'vs single':>9s}" if single else ""))
    for name, m, s in rows:
        print(f"{name:52s} {m:8.5f} {m / search_mse:9.2f} {s:9.3f} {search_s / s:9.0f}"
              + (f" {single[0] / s:9.0f}" if single else ""))
    if single:
        print("speed-up: against the batched search; vs single: against the search one image at a time")


if __name__ == "__main__":
    main()
