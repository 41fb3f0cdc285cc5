"""Closed loop against open loop on the simulated arm: does looking at the paper between passes help?

    python benchmarks/bench_robot_closed_loop.py [--faces 8] [--strokes 200] [--passes 4]

The arm has errors its calibration does not model (links ±3 mm, 2° play, sag, the sheet tilted
2 mm; calibrated from 9 simulated touches), the paint model is on (width from press depth,
thinning, skipping when the brush runs low: it holds 180 mm, a dip every 150 mm) and the sheet is
photographed by the simulated webcam; the canvas is 190 mm on the 200 mm sheet. Open loop plans
the whole budget from a white canvas (greedy planner, 128 px, 10 paints) and paints it; closed
loop plans it in ``--passes`` shares, each from the canvas photographed after the one before
(camera/closed_loop.py). Printed per image: MSE of the final photographed canvas against the
photo, both ways, and their ratio; then the mean ratio with its spread over the n images
(astronaut and the first faces of faces/val).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

from brushbot.core.image_io import load_image, resize_to_width
from brushbot.core.palette import photo_paints
from brushbot.planners.registry import make_planner
from brushbot.robot import calibration as calib
from brushbot.robot.calibration_run import Calibrator
from brushbot.robot.camera.closed_loop import LoopOptions, paint_in_passes
from brushbot.robot.camera.compare import crop_canvas
from brushbot.robot.camera.rectify import rectify
from brushbot.robot.compiler import CompileOptions, compile_plan
from brushbot.robot.estimate import estimate
from brushbot.robot.job import connect
from brushbot.robot.journal import Journal
from brushbot.robot.runner import Runner
from brushbot.robot.sim import protocol_sim
from brushbot.robot.sim.arm_errors import ArmErrors
from brushbot.robot.sim.camera import photograph
from brushbot.robot.sim.human import SimulatedHuman
from brushbot.robot.sim.paint_model import PaintModel
from brushbot.robot.sim.world import World

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
from sim_touch import touch_session  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
FACES = Path("/work/shared/data/faces/val")
#: The default sheet 10 mm farther out (as bench_robot_calibration: the longer real brush reaches it).
PAPER = calib.Paper((330.0, 100.0, 0.0), (330.0, -100.0, 0.0), (130.0, 100.0, 0.0))
NOMINAL = calib.Calibration(paper=PAPER)


def tilted(paper: calib.Paper, rise_mm: float) -> calib.Paper:
    """The sheet with its far edge ``rise_mm`` higher than its near edge (a tilted board)."""
    up = lambda v: (v[0], v[1], v[2] + rise_mm)  # noqa: E731
    return replace(paper, tl=up(paper.tl), tr=up(paper.tr))
CAPACITY_MM = 180.0


def new_world(seed: int) -> World:
    return World(cal=NOMINAL, errors=ArmErrors.unmodelled(), true_paper=tilted(PAPER, 2.0),
                 paint_model=PaintModel(seed=seed), capacity_mm=CAPACITY_MM)


def fitted_calibration() -> calib.Calibration:
    protocol_sim.register("cl-cal", new_world(0))
    link = connect("sim://cl-cal")
    c = Calibrator(NOMINAL, link)
    touch_session(c, protocol_sim.entry("cl-cal")["world"], "tybncFeeeeF")
    c.finish()
    link.ser.close()
    protocol_sim.forget("cl-cal")
    return c.cal


def run(target: np.ndarray, cal: calib.Calibration, passes: int, strokes: int, seed: int) -> float:
    name = f"cl-{passes}"
    world = new_world(seed)
    protocol_sim.register(name, world, reset_on_open=False)
    link = connect(f"sim://{name}")
    shot = [0]

    def paint_and_look(painting: object) -> np.ndarray:
        plan = compile_plan(painting, cal, CompileOptions())  # type: ignore[arg-type]
        scratch = Journal("", "", None, cal.sha256(), "", {}, len(plan.steps), path=os.devnull)
        Runner(plan, painting, cal, CompileOptions(), link, scratch, SimulatedHuman(link.ser),  # type: ignore[arg-type]
               estimate(plan).step_s).run()
        shot[0] += 1
        r = rectify(photograph(world, shot=shot[0]), cal.paper.width_mm, cal.paper.height_mm)
        c = painting.canvas  # type: ignore[attr-defined]
        return crop_canvas(r.sheet, r.px_per_mm, (cal.paper.width_mm, cal.paper.height_mm),
                           (c.width_mm, c.height_mm))

    palette = photo_paints(target, 10, seed=0)
    try:
        opts = LoopOptions(strokes=strokes, passes=passes, width_mm=190.0)
        res = paint_in_passes(target, make_planner("greedy"), palette, opts, paint_and_look)
    finally:
        link.ser.close()
        protocol_sim.forget(name)
    return float(((res.photos[-1] - target) ** 2).mean())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--faces", type=int, default=8)
    ap.add_argument("--strokes", type=int, default=200)
    ap.add_argument("--passes", type=int, default=4)
    args = ap.parse_args()
    import torch

    torch.set_num_threads(1)
    images = [ROOT / "examples" / "astronaut.png", *sorted(FACES.glob("*.jpg"))[: args.faces]]
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["BRUSHBOT_STATE_DIR"] = tmp
        cal = fitted_calibration()
        print(f"{'image':<16} {'open loop MSE':>14} {f'closed ({args.passes} passes)':>20} {'ratio':>7}")
        ratios = []
        for i, path in enumerate(images):
            img = resize_to_width(load_image(path), 128)
            side = min(img.shape[:2])
            target = np.ascontiguousarray(img[:side, :side], dtype=np.float32)  # the square sheet
            open_mse = run(target, cal, 1, args.strokes, i)
            closed_mse = run(target, cal, args.passes, args.strokes, i)
            ratios.append(closed_mse / open_mse)
            print(f"{path.name:<16} {open_mse:14.4f} {closed_mse:20.4f} {ratios[-1]:7.3f}", flush=True)
    r = np.array(ratios)
    print(f"n = {len(r)}: closed / open MSE mean {r.mean():.3f} (sd {r.std(ddof=1):.3f}, "
          f"min {r.min():.3f}, max {r.max():.3f}); closed better on {(r < 1).sum()} of {len(r)}")


if __name__ == "__main__":
    main()
