"""Search planner quality and speed on the example portrait (astronaut, 128², paper brush).

Target: MSE ≤ 0.011 at 200 strokes in ≤ 10 s wall on 2 CPU cores.
Run with `python benchmarks/bench_search.py`.
"""

from __future__ import annotations

import time
from pathlib import Path

import torch

from brushbot.core.brush import Brush
from brushbot.core.image_io import load_image, resize_to_width
from brushbot.objectives.losses import mse
from brushbot.planners.search import SearchPlanner

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "astronaut.png"


def main() -> None:
    target = torch.from_numpy(resize_to_width(load_image(EXAMPLE), 128)).permute(2, 0, 1)[None]
    checkpoints = (10, 30, 100, 200)
    marks: dict[int, tuple[float, float]] = {}
    start = time.perf_counter()
    state = {}

    def progress(done: int, total: int) -> None:
        state["t"] = time.perf_counter() - start
        state["n"] = done

    planner = SearchPlanner(loss="l2", seed=0)
    canvas = None
    done = 0
    for n in checkpoints:
        plan = planner.plan(target, n - done, Brush(), canvas=canvas, progress=progress)
        canvas = plan.canvas
        done = n
        marks[n] = (float(mse(canvas, target)), time.perf_counter() - start)
    print(f"torch threads: {torch.get_num_threads()}")
    print(f"{'strokes':>8s} {'MSE':>9s} {'seconds':>9s}")
    for n, (m, s) in marks.items():
        print(f"{n:8d} {m:9.5f} {s:9.2f}")


if __name__ == "__main__":
    main()
