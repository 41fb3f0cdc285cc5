"""Policy planner speed, against the issue-3 targets:

- 200 strokes at 128² (one painting, no tiling) in ≤ 0.1 s;
- the default `brushbot paint` of a 512-px photo (≥ 1000 strokes with tiling) in ≤ 5 s end to
  end, start-up included (measured as a subprocess).

Run: `python benchmarks/bench_policy.py [--policy cm-l1]`.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import torch

from brushbot.core.brush import Brush
from brushbot.core.image_io import load_image, resize_to_width
from brushbot.planners.policy import PolicyPlanner

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "astronaut.png"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--policy", default="cm-l1")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    planner = PolicyPlanner.from_name(args.policy)
    target = torch.from_numpy(resize_to_width(load_image(EXAMPLE), 128)).permute(2, 0, 1)[None]
    masks = torch.rand(1, 1, 128, 128) if planner.policy.spec.use_mask else None
    planner.plan(target, 200, Brush(), masks=masks)
    best = float("inf")
    for _ in range(args.repeats):
        t = time.perf_counter()
        planner.plan(target, 200, Brush(), masks=masks)
        best = min(best, time.perf_counter() - t)
    photo = resize_to_width(load_image(EXAMPLE), 512)
    with tempfile.TemporaryDirectory() as tmp:
        from brushbot.core.image_io import save_png

        src = Path(tmp) / "photo512.png"
        save_png(src, photo)
        cmd = [sys.executable, "-m", "brushbot", "paint", str(src), "-o", str(Path(tmp) / "out"),
               "--policy", args.policy]
        t = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        end_to_end = time.perf_counter() - t
        n = len(json.loads((Path(tmp) / "out" / "strokes.json").read_text())["strokes"])
    print(f"torch threads: {torch.get_num_threads()}   policy: {args.policy}")
    print(f"{'case':52s} {'seconds':>8s} {'target':>7s}")
    print(f"{'200 strokes, 128², one painting (best of ' + str(args.repeats) + ')':52s} {best:8.3f} {'0.1':>7s}")
    print(f"{f'brushbot paint 512-px photo, {n} strokes, end to end':52s} {end_to_end:8.2f} {'5':>7s}")


if __name__ == "__main__":
    main()
