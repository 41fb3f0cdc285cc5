"""Streaming motion: does the ETA match the simulated board's clock, and do moves use the queue?

    python benchmarks/bench_robot_stream.py [--strokes 200] [--photo examples/astronaut.png]

Plans the photo (greedy planner, no tiles, 256 px), compiles it for the default calibration and
paints it on the simulator, whose wire (115200 baud, 1 ms USB latency each way) runs in virtual
time: a move sent after the previous one's reply finds the board idle for a round trip. Printed
per host: the ETA (estimate, timed by link_timing.step_times), the board's clock at the end
(virtual seconds of motion and waiting), the ETA's error, and the share of moves that arrived
while the board was still busy (queued). ``stop-and-go`` is the same runner
keeping one move on the board at a time (``Runner(queue=1)``), for comparison.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

from brushbot.core import strokes_file
from brushbot.core.image_io import load_image
from brushbot.painter import PaintOptions, paint_image
from brushbot.planners.registry import make_planner
from brushbot.robot.compiler import CompileOptions
from brushbot.robot.job import prepare
from brushbot.robot.protocol import QUEUE
from brushbot.robot.sim.clocked_run import clocked_run

ROOT = Path(__file__).resolve().parents[1]


def paint_on_sim(strokes: Path, queue: int) -> tuple[float, float, float, int]:
    """(ETA s, board clock s, queued share, moves) of one run."""
    job = prepare(strokes, None, "sim://stream", CompileOptions(), journal_path=os.devnull)
    clock, board = clocked_run(job, "stream", queue=queue)
    return job.est.total_s, board, clock.queued_share, clock.queued + clock.idle


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--strokes", type=int, default=200)
    ap.add_argument("--photo", type=Path, default=ROOT / "examples" / "astronaut.png")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["BRUSHBOT_STATE_DIR"] = str(Path(tmp) / "state")
        os.environ["BRUSHBOT_CONFIG_DIR"] = str(Path(tmp) / "config")
        opts = PaintOptions(strokes=args.strokes, tiles=1, size=256)
        painting = paint_image(load_image(args.photo), make_planner("greedy"), opts).painting
        strokes = Path(tmp) / "strokes.json"
        strokes_file.save(painting, strokes)
        print(f"{args.photo.name}, {args.strokes} strokes")
        print(f"{'host':<14} {'ETA s':>8} {'board clock s':>14} {'ETA error':>10} "
              f"{'queued':>8} {'moves':>7}")
        for label, queue in (("streaming", QUEUE), ("stop-and-go", 1)):
            eta, board, share, moves = paint_on_sim(strokes, queue)
            print(f"{label:<14} {eta:8.1f} {board:14.1f} {(eta - board) / board:+10.2%} "
                  f"{share:8.1%} {moves:7d}")


if __name__ == "__main__":
    main()
