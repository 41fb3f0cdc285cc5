"""`brushbot evaluate` in one process against the same command on N local workers, side by side
in one run: wall time, paintings (planner × image) per second in all and per worker, and whether
the outputs (evaluation.csv, every grid) are byte for byte the serial run's.

Target (a 2-core machine): 200 faces × 3 planners on 2 workers ≥ 1.8 × the serial throughput,
outputs equal. Each side is the real command in a fresh process (imports and, for the workers,
the local cluster's start are in its time), both with the same --batch (a shard is a batch, and
the batch is what a planner seeds by, so the outputs can be equal).

    python benchmarks/bench_cluster.py --faces ../shared/data/faces/val --images 200
    python benchmarks/bench_cluster.py --faces ../shared/data/faces/val --images 10 \
        --policies cm-l1,l1,l2,cm-l2,gan --every 1 --batch 2          # the paper's protocol, per worker
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from PIL import Image

RUN_CLI = "from brushbot.cli.app import main; main()"


def run(args: argparse.Namespace, workers: int, out: Path) -> float:
    """Wall seconds of one `brushbot evaluate` with ``workers`` workers (its output in ``out``)."""
    cmd = [sys.executable, "-c", RUN_CLI, "evaluate", "--images", str(args.faces), "--limit", str(args.images),
           "--policies", args.policies, "--strokes", str(args.strokes), "--batch", str(args.batch),
           "--workers", str(workers), "-o", str(out)]
    if args.every:
        cmd += ["--every", str(args.every)]
    t = time.perf_counter()
    with open(out.with_suffix(".log"), "wb") as log:
        done = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT)
    wall = time.perf_counter() - t
    if done.returncode != 0:
        sys.exit(f"bench_cluster: {' '.join(cmd)} failed (exit {done.returncode}); see {out.with_suffix('.log')}")
    return wall


def same_outputs(a: Path, b: Path) -> bool:
    """evaluation.csv byte for byte, and every grid pixel for pixel."""
    if (a / "evaluation.csv").read_bytes() != (b / "evaluation.csv").read_bytes():
        return False
    grids = sorted(p.name for p in (a / "grids").iterdir())
    if grids != sorted(p.name for p in (b / "grids").iterdir()):
        return False
    return all(np.array_equal(np.asarray(Image.open(a / "grids" / g)), np.asarray(Image.open(b / "grids" / g)))
               for g in grids)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--faces", type=Path, required=True)
    ap.add_argument("--images", type=int, default=200)
    ap.add_argument("--policies", default="cm-l1,l1,l2", help="comma-separated planners, as evaluate takes them")
    ap.add_argument("--strokes", type=int, default=750)
    ap.add_argument("--every", type=int, default=None, help="score every N strokes (1: the paper's protocol)")
    ap.add_argument("--batch", type=int, default=10, help="images a shard (both sides)")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    n_images = min(args.images, len(list(p for p in args.faces.iterdir() if p.suffix.lower() in {".jpg", ".png"})))
    paintings = n_images * len(args.policies.split(","))
    with tempfile.TemporaryDirectory() as tmp:
        serial_out, cluster_out = Path(tmp) / "serial", Path(tmp) / "workers"
        serial = run(args, 1, serial_out)
        cluster = run(args, args.workers, cluster_out)
        equal = same_outputs(serial_out, cluster_out)
    every = f", scored every {args.every}" if args.every else ""
    print(f"evaluate: {n_images} images × {args.policies} ({paintings} paintings), {args.strokes} strokes{every}, "
          f"batch {args.batch}")
    print(f"{'run':<22}{'wall s':>9}{'paintings/s':>13}{'per worker':>12}{'speed-up':>10}")
    for name, wall, workers in (("serial (1 process)", serial, 1), (f"{args.workers} workers", cluster, args.workers)):
        rate = paintings / wall
        print(f"{name:<22}{wall:>9.1f}{rate:>13.3f}{rate / workers:>12.3f}{serial / wall:>9.2f}×")
    print(f"outputs equal to the serial run's: {'yes' if equal else 'NO'}")
    if not equal:
        sys.exit(1)


if __name__ == "__main__":
    main()
