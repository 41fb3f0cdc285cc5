"""How well touch calibration lands the brush on a simulated Braccio built with errors.

    python benchmarks/bench_robot_calibration.py [--backlash 0.5] [--unmodelled]

The arm: 5 % gain error on shoulder and elbow, horns 1–2° off, the brush 20 mm longer than the
calibration believes, 0.5° of play (ArmErrors.typical). A simulated human jogs the tip onto each
mark until it is within 0.2 mm (fitting after the first five marks, and again after all nine);
then the calibration sends the tip to a 9 × 9 grid over a 190 mm canvas (serpentine, so the play
reverses) and the real tip's worst height and in-plane errors are printed: for the three corners
alone (offsets only), and for 5 and 9 marks with the fit. ``--unmodelled``: the same arm with
errors the fit does not model as such (upper arm +3 mm, forearm −3 mm, base +2 mm, 2° of play,
0.5° of shoulder sag at full reach) over a sheet whose far edge is 2 mm higher; 9 marks; then the
same with the second mark touched 10 mm beside it: the fit must name it and leave nothing to save.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from brushbot.core.brush import Canvas
from brushbot.robot import calibration as calib
from brushbot.robot import kinematics
from brushbot.robot.backlash import Compensator
from brushbot.robot.calibration_run import Calibrator
from brushbot.robot.job import connect
from brushbot.robot.placement import place
from brushbot.robot.sim import protocol_sim
from brushbot.robot.sim.arm_errors import ArmErrors
from brushbot.robot.sim.world import World

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
from sim_touch import touch_session  # noqa: E402

#: The default sheet 10 mm farther out: the longer real brush cannot reach its near edge middle.
PAPER = calib.Paper((330.0, 100.0, 0.0), (330.0, -100.0, 0.0), (130.0, 100.0, 0.0))


def landing(world: World, link: object, cal: calib.Calibration, side: float = 190.0) -> tuple[float, float]:
    pl, comp = place(cal, Canvas(side, 1.0)), Compensator(cal)
    margin = (world.paper.width_mm - side) / 2
    us = np.linspace(3, side - 3, 9)
    grid = [(u, v) for j, v in enumerate(us) for u in (us if j % 2 == 0 else us[::-1])]
    pts = [(side / 2 + 20, side / 2 - 20), *grid]  # a lead-in: the host learns each joint's direction
    dz, dxy = [], []
    for i, uv in enumerate(pts):
        ik = kinematics.inverse(cal, pl.to_robot(np.array(uv))[None])
        if not ik.ok[0]:
            continue
        if not link.move(comp.command(ik.servo[0]), 20.0, 1.0).ok:  # type: ignore[attr-defined]
            raise RuntimeError(f"the arm refused the move to {uv}")
        if i:
            dz.append(abs(float(world.sheet.height_above(world.last_tip))))
            dxy.append(float(np.linalg.norm(world.sheet.to_canvas(world.last_tip) - np.add(uv, margin))))
    return max(dz), max(dxy)


def tilted(paper: calib.Paper, rise_mm: float) -> calib.Paper:
    """The sheet with its far edge ``rise_mm`` higher than its near edge (a tilted board)."""
    up = lambda v, dz: (v[0], v[1], v[2] + dz)  # noqa: E731
    return replace(paper, tl=up(paper.tl, rise_mm), tr=up(paper.tr, rise_mm))


def run(keys: str, errors: ArmErrors, true_paper: calib.Paper = PAPER, bad: int | None = None) -> str:
    nominal = calib.Calibration(paper=PAPER)
    world = World(cal=nominal, errors=errors, true_paper=true_paper)
    protocol_sim.register("bench", world)
    link = connect("sim://bench")
    c = Calibrator(nominal, link)
    msg = touch_session(c, world, keys, bad) or "three corners, offsets only"
    if bad is not None:
        link.ser.close()  # type: ignore[attr-defined]
        protocol_sim.forget("bench")
        saved = "nothing to save" if c.key("q").startswith("not saved") else "q would SAVE this fit"
        return f"{len(c.touches)} marks, mark {bad + 1} touched 10 mm off: {c.refused or msg}; {saved}"
    dz, dxy = landing(world, link, c.cal)
    link.ser.close()  # type: ignore[attr-defined]
    protocol_sim.forget("bench")
    return f"{len(c.touches)} marks: height error max {dz:.2f} mm, in plane max {dxy:.2f} mm  ({msg})"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--backlash", type=float, default=0.5)
    ap.add_argument("--unmodelled", action="store_true", help="links ±3 mm, 2° play, 0.5° sag, the sheet "
                    "tilted 2 mm: errors the fit does not model")
    args = ap.parse_args()
    if args.unmodelled:  # the far corners last: the uncalibrated model cannot reach them
        print(run("bnceeeeFtyF", ArmErrors.unmodelled(), tilted(PAPER, 2.0)))
        print(run("bnceeeeFtyF", ArmErrors.unmodelled(), tilted(PAPER, 2.0), bad=1))
        return
    errors = replace(ArmErrors.typical(), backlash_deg=args.backlash)
    print(run("tyb", errors))
    print(run("tybncF", errors))
    print(run("tybncFeeeeF", errors))


if __name__ == "__main__":
    main()
