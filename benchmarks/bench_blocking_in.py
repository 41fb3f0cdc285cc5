"""What blocking in costs: the default planner with and without its blocking-in phase, side by side.

    python benchmarks/bench_blocking_in.py [--repeats 3]

Two timings, each best of ``--repeats``, one torch thread, the two planners alternating:
200 strokes at 128² (the planner alone, as `brushbot paint --tiles 1 -k 0` plans), and the
512-px default paint of the bundled astronaut (`paint_image`: 10 paints, 200 + 25 × 125 strokes).
Prints a table and the ratio of each.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from brushbot.core.brush import Brush
from brushbot.core.image_io import load_image, resize_to_width
from brushbot.painter import PaintOptions, paint_image
from brushbot.perception.content_mask import content_masks
from brushbot.planners.greedy.block_in import BlockIn
from brushbot.planners.registry import make_planner

ROOT = Path(__file__).resolve().parents[1]


def planners() -> dict[str, object]:
    base = make_planner("greedy", reward="cm-l1")
    return {"without": replace(base, blocking=BlockIn(strokes=0)), "blocking": base}


def best(fn, repeats: int) -> float:  # noqa: ANN001
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    torch.set_num_threads(1)
    photo = load_image(ROOT / "examples" / "astronaut.png")
    small = torch.from_numpy(np.ascontiguousarray(resize_to_width(photo, 128).transpose(2, 0, 1))).float()[None]
    mask = content_masks(small)
    ps = planners()
    rows: dict[str, dict[str, float]] = {name: {} for name in ps}
    for _ in range(args.repeats):  # alternate, so drift of the machine hits both alike
        for name, p in ps.items():
            t = best(lambda p=p: p.plan(small, 200, Brush(), masks=mask), 1)
            rows[name]["128"] = min(rows[name].get("128", 1e9), t)
    opts = PaintOptions()
    for _ in range(args.repeats):
        for name, p in ps.items():
            t = best(lambda p=p: paint_image(photo, p, opts), 1)
            rows[name]["512"] = min(rows[name].get("512", 1e9), t)
    print(f"best of {args.repeats}, one thread")
    print("| planner | 200 strokes at 128² (s) | 512-px paint (s) |\n|---|---|---|")
    for name, r in rows.items():
        print(f"| {name} | {r['128']:.3f} | {r['512']:.2f} |")
    a, b = rows["blocking"], rows["without"]
    print(f"| ratio | {a['128'] / b['128']:.2f}x | {a['512'] / b['512']:.2f}x |")


if __name__ == "__main__":
    main()
