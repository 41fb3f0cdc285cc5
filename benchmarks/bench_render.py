"""Renderer speed: differentiable raster (forward, forward+backward) and export raster.

Prints a table; run with `python benchmarks/bench_render.py`. Target: forward+backward
≤ 1 ms per stroke at 128², batched, on 2 CPU cores.
"""

from __future__ import annotations

import time

import numpy as np
import torch

from brushbot.core.brush import Brush, Canvas
from brushbot.core.painting import Painting
from brushbot.render.export import render_painting
from brushbot.render.raster import blank, composite


def random_ctrl(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.clip(rng.random((n, 1, 2)) + (rng.random((n, 3, 2)) - 0.5) * 0.5, 0, 1)


def timed(fn, repeats: int = 5) -> float:
    fn()
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def main() -> None:
    brush = Brush()
    rows = []
    for b, k in [(32, 5), (96, 5), (1, 200)]:
        ctrl = torch.tensor(random_ctrl(b * k), dtype=torch.float32).view(b, k, 3, 2)
        rgb = torch.rand(b, k, 3)
        canvas = blank(b, 128, 128)

        def fwd(canvas=canvas, ctrl=ctrl, rgb=rgb):
            with torch.no_grad():
                composite(canvas, ctrl, rgb, brush)

        def fwd_bwd(canvas=canvas, ctrl=ctrl, rgb=rgb):
            c = ctrl.clone().requires_grad_()
            r = rgb.clone().requires_grad_()
            composite(canvas, c, r, brush).mean().backward()

        n = b * k
        rows.append((f"torch raster 128², B={b} × K={k}", timed(fwd) * 1e3 / n, timed(fwd_bwd) * 1e3 / n))
    for width in (512, 2048):
        p = Painting.from_arrays(Canvas(), brush, random_ctrl(1000, 1), np.random.rand(1000, 3))
        ms = timed(lambda p=p, width=width: render_painting(p, width), 2) * 1e3 / 1000
        rows.append((f"export raster {width} px, 1000 strokes", ms, float("nan")))
    print(f"torch threads: {torch.get_num_threads()}")
    print(f"{'case':45s} {'fwd ms/stroke':>14s} {'fwd+bwd ms/stroke':>18s}")
    for name, f, fb in rows:
        print(f"{name:45s} {f:14.3f} {fb:18.3f}")


if __name__ == "__main__":
    main()
