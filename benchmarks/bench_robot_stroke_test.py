"""`robot stroke-test` on the simulator: how close is the fitted brush to the simulator's own?

    python benchmarks/bench_robot_stroke_test.py [--seeds 5]

Paints the test sheet on the simulated arm with the paint model (sim/paint_model.py), photographs
it with the simulated webcam (a new noise and lamp seed per run), and fits the brush
(camera/stroke_fit.py). Printed per press stroke, at the depth the fit pairs with it (how deep
the tip really went, from the arm's kinematics): the paint model's width there (``model``: its
curve plus the bristles' first touch, the truth), the width on the simulator's own sheet image
measured the same way (``sheet``), and the photo's fit (mean over seeds); then the largest
errors, the thinning and the run-out of one dip against the truth.
"""

from __future__ import annotations

import argparse
import os
import tempfile

import numpy as np

from brushbot.robot import calibration as calib
from brushbot.robot import stroke_test
from brushbot.robot.camera.rectify import rectify
from brushbot.robot.camera.stroke_fit import StrokeModel, fit
from brushbot.robot.job import connect
from brushbot.robot.sim import protocol_sim
from brushbot.robot.sim.camera import CameraModel, photograph
from brushbot.robot.sim.human import SimulatedHuman
from brushbot.robot.sim.paint_model import PaintModel
from brushbot.robot.sim.world import TOUCH_MM, World


def one(seed: int) -> tuple[StrokeModel, StrokeModel, World]:
    cal = calib.Calibration()
    world = World(paint_model=PaintModel(seed=seed), px_per_mm=5.0)
    protocol_sim.register("bench-st", world)
    link = connect("sim://bench-st")
    sheet = stroke_test.layout(cal)
    try:
        stroke_test.paint(sheet, cal, link, SimulatedHuman(link.ser))
    finally:
        link.ser.close()
        protocol_sim.forget("bench-st")
    rng = np.random.default_rng(seed)
    model = CameraModel(vignette=rng.uniform(0.1, 0.4), light_gain=tuple(rng.uniform(0.8, 1.05, 3)), seed=seed)
    r = rectify(photograph(world, model=model), cal.paper.width_mm, cal.paper.height_mm, px_per_mm=5.0)
    return fit(r.sheet, 5.0, sheet), fit(world.image.astype(np.float32) / 255.0, 5.0, sheet), world


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["BRUSHBOT_STATE_DIR"] = tmp
        runs = [one(s) for s in range(args.seeds)]
    press = np.asarray(runs[0][0].press_mm)
    truth = PaintModel().width_mm(press + TOUCH_MM)
    photo = np.array([r[0].width_mm for r in runs])
    sheet = np.array([r[1].width_mm for r in runs])
    print(f"n = {args.seeds} test sheets (paint grain, lamp and noise seeds)")
    print(f"{'press mm':>9} {'model mm':>9} {'sheet mm':>9} {'photo fit mm':>13}")
    for i, p in enumerate(press):
        print(f"{p:9.2f} {truth[i]:9.2f} {sheet[:, i].mean():9.2f} {photo[:, i].mean():13.2f}")
    print(f"photo fit vs sheet: max |error| {np.abs(photo - sheet).max():.2f} mm; "
          f"vs model: max |error| {np.abs(photo - truth).max():.2f} mm, mean {np.abs(photo - truth).mean():.2f} mm")
    w = runs[0][2]
    p = PaintModel()
    run_out = np.array([r[0].run_out_mm for r in runs])
    thin = np.array([r[0].thin_per_mm for r in runs])
    print(f"run-out of one dip: {run_out.mean():.0f} ± {run_out.std(ddof=1) if len(runs) > 1 else 0:.0f} mm "
          f"(truth {w.capacity_mm * (1 - 0.9 * p.skip_below):.0f}); thinning {thin.mean() * 100:.4f} %/mm "
          f"(truth {p.thin / w.capacity_mm * 100:.4f})")


if __name__ == "__main__":
    main()
