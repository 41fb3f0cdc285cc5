"""Greedy and policy planner speed, against the speed targets:

- 200 strokes at 128² (one painting, no tiling) in ≤ 0.25 s;
- the default `brushbot paint` of a 512-px photo (≥ 1000 strokes with tiling) in ≤ 5 s end to
  end, start-up included (measured as a subprocess).

Run: `python benchmarks/bench_policy.py [--planner greedy | --planner policy --policy l2]
[--late-bundle 20 5 --rounds 3] [--grid 16 ...] [--against CHECKOUT ...]`
(``--late-bundle 5``: the trained bundle size from stroke 80 on; without it the planner's own
schedule, as `brushbot paint` paints). ``--against`` paints the same photo end to end with
other checkouts of brushbot (their ``src/`` first on the path, their own defaults), alternating
with this one in every round: the machine's speed drifts, so only such side-by-side ratios count.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import torch

from brushbot.core.brush import Brush
from brushbot.core.image_io import load_image, resize_to_width
from brushbot.planners.bundles import BundleSettings
from brushbot.planners.registry import make_planner

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "astronaut.png"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--planner", default="greedy", choices=("greedy", "policy"))
    ap.add_argument("--policy", default="cm-l1", help="with --planner policy")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--late-bundle", type=int, nargs="+", default=[None],
                    help="strokes per bundle late in the horizon (from stroke 80 of 200; default: the planner's own); "
                         "several values are "
                         "measured in alternation (the machine's timing drifts)")
    ap.add_argument("--grid", type=int, nargs="*", default=[],
                    help="also time the greedy planner at 128² with these gain-map grids (cells per side), "
                         "in the same alternation")
    ap.add_argument("--rounds", type=int, default=1, help="end-to-end paints per value, alternated")
    ap.add_argument("--against", type=Path, nargs="*", default=[],
                    help="other brushbot checkouts whose default paint is timed alongside, alternating")
    args = ap.parse_args()
    target = torch.from_numpy(resize_to_width(load_image(EXAMPLE), 128)).permute(2, 0, 1)[None]
    policy = args.policy if args.planner == "policy" else None
    planners = {n: make_planner(args.planner, policy=policy, bundles=BundleSettings(late_bundle=n))
                for n in args.late_bundle}
    grids = {g: replace(make_planner("greedy"), grid=g) for g in args.grid}
    masks = torch.rand(1, 1, 128, 128) if planners[args.late_bundle[0]].uses_mask else None
    best = dict.fromkeys([*planners, *(f"grid {g}" for g in grids)], float("inf"))
    timed = [*planners.items(), *((f"grid {g}", p) for g, p in grids.items())]
    for _, planner in timed:  # warm-up
        planner.plan(target, 200, Brush(), masks=masks if planner.uses_mask else None)
    for _ in range(args.repeats):
        for n, planner in timed:
            t = time.perf_counter()
            planner.plan(target, 200, Brush(), masks=masks if planner.uses_mask else None)
            best[n] = min(best[n], time.perf_counter() - t)
    photo = resize_to_width(load_image(EXAMPLE), 512)
    ends: dict[int, list[float]] = {n: [] for n in planners}
    counts = {}
    others: dict[Path, list[float]] = {c: [] for c in args.against}
    other_counts: dict[Path, int] = {}
    with tempfile.TemporaryDirectory() as tmp:
        from brushbot.core.image_io import save_png

        src = Path(tmp) / "photo512.png"
        save_png(src, photo)
        for _ in range(args.rounds):
            for n in planners:
                cmd = [sys.executable, "-m", "brushbot", "paint", str(src), "-o", str(Path(tmp) / "out"),
                       "--planner", args.planner, *(["--policy", policy] if policy else []),
                       *(["--late-bundle", str(n)] if n else [])]
                t = time.perf_counter()
                subprocess.run(cmd, check=True, capture_output=True)
                ends[n].append(time.perf_counter() - t)
                counts[n] = len(json.loads((Path(tmp) / "out" / "strokes.json").read_text())["strokes"])
            for i, checkout in enumerate(args.against):
                out = Path(tmp) / f"against{i}"
                env = {**os.environ, "PYTHONPATH": str(checkout.resolve() / "src")}
                t = time.perf_counter()
                subprocess.run([sys.executable, "-m", "brushbot", "paint", str(src), "-o", str(out)], check=True,
                               capture_output=True, env=env)
                others[checkout].append(time.perf_counter() - t)
                other_counts[checkout] = len(json.loads((out / "strokes.json").read_text())["strokes"])
    print(f"torch threads: {torch.get_num_threads()}   planner: {args.planner} {policy or ''}")
    print("late bundle 0: the planner's own schedule")
    print(f"{'case':60s} {'seconds':>16s} {'target':>7s}")
    for n in planners:
        print(f"{f'late bundle {n or 0}: 200 strokes, 128², one painting (best of {args.repeats})':60s} "
              f"{best[n]:16.3f} {'0.25':>7s}")
    for g in grids:
        print(f"{f'greedy, {g}² map: 200 strokes, 128², one painting (best of {args.repeats})':60s} "
              f"{best[f'grid {g}']:16.3f} {'0.25':>7s}")
    for n in planners:
        times = " / ".join(f"{t:.2f}" for t in ends[n])
        label = f"late bundle {n or 0}: paint 512-px photo, {counts[n]} strokes, end to end"
        print(f"{label:60s} {times:>16s} {'5':>7s}")
    for checkout, runs in others.items():
        times = " / ".join(f"{t:.2f}" for t in runs)
        label = f"{checkout.name}: paint 512-px photo, {other_counts[checkout]} strokes, end to end"
        print(f"{label:60s} {times:>16s} {'5':>7s}")


if __name__ == "__main__":
    main()
