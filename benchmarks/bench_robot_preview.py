"""Does ``robot run --dry-run --preview`` show what the user's calibrated arm paints?

    python benchmarks/bench_robot_preview.py [--strokes 36]

A simulated Braccio with errors (ArmErrors.typical) is calibrated by touching nine marks; the
preview then paints a plan of random strokes on the simulator built from that calibration alone
(no errors given: the arm the calibration describes, its play and its sheet's height map). The
table gives the IoU of the preview's paint against the plan's render, and, for comparison, the
same calibration previewed with ``--sim-errors typical`` stacked on top.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

import cv2
import numpy as np

from brushbot.core import strokes_file
from brushbot.core.brush import Brush, Canvas
from brushbot.core.painting import Painting
from brushbot.core.palette import PaletteColor
from brushbot.render.export import render_painting
from brushbot.robot import calibration as calib
from brushbot.robot.calibration_run import Calibrator
from brushbot.robot.compiler import CompileOptions
from brushbot.robot.job import connect, prepare
from brushbot.robot.sim import protocol_sim
from brushbot.robot.sim.arm_errors import ArmErrors
from brushbot.robot.sim.preview import preview
from brushbot.robot.sim.world import World

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
from sim_touch import touch_session  # noqa: E402

PAPER = calib.Paper((330.0, 100.0, 0.0), (330.0, -100.0, 0.0), (130.0, 100.0, 0.0))


def random_plan(n: int, seed: int = 3) -> Painting:
    """Random strokes over a 200 mm canvas, some running to its edges, in four colours."""
    rng = np.random.default_rng(seed)
    p0 = rng.uniform(0.08, 0.92, (n, 1, 2))
    ctrl = np.concatenate([p0, p0 + rng.normal(0, 0.12, (n, 2, 2))], 1).clip(0.0, 1.0)
    pal = [PaletteColor(tuple(rng.random(3)), 0.25) for _ in range(4)]
    col = rng.integers(0, 4, n)
    return Painting.from_arrays(Canvas(200.0, 1.0), Brush(), ctrl, np.array([pal[c].rgb for c in col]),
                                color=col, palette=pal)


def fitted_calibration(path: Path) -> calib.Calibration:
    nominal = calib.Calibration(paper=PAPER)
    world = World(cal=nominal, errors=ArmErrors.typical(), true_paper=PAPER)
    protocol_sim.register("bench-cal", world)
    link = connect("sim://bench-cal")
    c = Calibrator(nominal, link)
    touch_session(c, world, "tybncFeeeeF")
    link.ser.close()  # type: ignore[attr-defined]
    protocol_sim.forget("bench-cal")
    calib.save(c.cal, path)
    return c.cal


def iou(png: Path, painting: Painting, cal: calib.Calibration) -> float:
    img = cv2.cvtColor(cv2.imread(str(png)), cv2.COLOR_BGR2RGB)
    px = img.shape[1] / cal.paper.width_mm
    w = int(round(painting.canvas.width_mm * px))
    x0 = int(round((img.shape[1] - w) / 2))
    y0 = int(round((img.shape[0] - w * painting.canvas.aspect) / 2))
    img = img[y0:y0 + int(round(w * painting.canvas.aspect)), x0:x0 + w]
    ref = render_painting(painting, img.shape[1])[: img.shape[0]]
    a, b = img.min(axis=2) < 250, ref.min(axis=2) < 250
    return float((a & b).sum() / (a | b).sum())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--strokes", type=int, default=36)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        os.environ["BRUSHBOT_STATE_DIR"] = str(d / "state")
        os.environ["BRUSHBOT_CONFIG_DIR"] = str(d / "config")
        cal = fitted_calibration(d / "fitted.json")
        painting = random_plan(args.strokes)
        strokes_file.save(painting, d / "strokes.json")
        job = prepare(d / "strokes.json", d / "fitted.json", "-", CompileOptions(), journal_path=os.devnull)
        print(f"{'preview arm':<40} {'IoU':>6}  (n = {args.strokes} strokes)")
        for label, errors in (("the calibration (no --sim-errors)", None),
                              ("the calibration + --sim-errors typical", "typical")):
            png = preview(job, d / "preview.png", errors)
            print(f"{label:<40} {iou(png, painting, cal):6.3f}")


if __name__ == "__main__":
    main()
