"""Calibration by touching marks, against a simulated arm built with errors (5 % gain error on two
joints, the brush 20 mm deeper than believed, 0.5° of play, horns off by 1–2°): after the fit, the
real tip must land within 0.5 mm of the sheet's height and 1 mm of the planned point in its plane."""

from __future__ import annotations

import numpy as np
import pytest

from brushbot.core.brush import Canvas
from brushbot.robot import calibration as calib
from brushbot.robot import kinematics
from brushbot.robot.backlash import Compensator
from brushbot.robot.calibration_run import Calibrator
from brushbot.robot.fit import Touch, fit_touches
from brushbot.robot.job import connect
from brushbot.robot.placement import place
from brushbot.robot.sim import protocol_sim
from brushbot.robot.sim.arm_errors import ArmErrors
from brushbot.robot.sim.world import World
from sim_touch import touch_mark

FIVE = "tybnc"


def landing_errors(world: World, link: object, cal: calib.Calibration, n: int = 9) -> tuple[float, float]:
    """Send the tip to a grid of sheet points (serpentine, so the play reverses), at touch height;
    the largest height and in-plane errors of where the real tip lands (mm)."""
    side = 190.0  # a canvas centred on the 200 mm sheet (the corners-only sheet is a little small)
    margin = (world.paper.width_mm - side) / 2, (world.paper.height_mm - side) / 2
    pl = place(cal, Canvas(side, 1.0))
    us = vs = np.linspace(3, side - 3, n)
    pts = [(u, v) for j, v in enumerate(vs) for u in (us if j % 2 == 0 else us[::-1])]
    pts.insert(0, (side / 2 + 20.0, side / 2 - 20.0))  # a lead-in: the host learns each joint's direction
    dz, dxy = [], []
    comp = Compensator(cal)  # the host's backlash compensation, as the runner applies it
    for i, uv in enumerate(pts):
        ik = kinematics.inverse(cal, pl.to_robot(np.array(uv))[None])
        if not ik.ok[0]:
            continue  # (the corners-only calibration believes a few points near the base out of reach)
        assert link.move(comp.command(ik.servo[0]), 20.0, 1.0).ok  # type: ignore[attr-defined]
        if i == 0:
            continue
        tip = world.last_tip
        dz.append(float(world.sheet.height_above(tip)))
        dxy.append(float(np.linalg.norm(world.sheet.to_canvas(tip) - np.add(uv, margin))))
    return float(np.abs(dz).max()), float(np.max(dxy))


#: A sheet 10 mm farther out than the default: the real arm's longer brush cannot reach the
#: default sheet's near edge middle.
FAR_PAPER = calib.Paper((330.0, 100.0, 0.0), (330.0, -100.0, 0.0), (130.0, 100.0, 0.0))


def _calibrate(name: str, keys: str, paper: calib.Paper | None = None) -> tuple[World, object, Calibrator]:
    nominal = calib.Calibration() if paper is None else calib.Calibration(paper=paper)
    world = World(cal=nominal, errors=ArmErrors.typical(), true_paper=nominal.paper)
    protocol_sim.register(name, world)
    link = connect(f"sim://{name}")
    c = Calibrator(nominal, link)
    w, h = c.sheet_mm
    for k in keys:
        frac = {"t": (0, 0), "y": (1, 0), "b": (0, 1), "n": (1, 1), "c": (0.5, 0.5)}[k]
        touch_mark(c, world, (frac[0] * w, frac[1] * h))
        c.key(k)
    return world, link, c


def test_five_touches_fit_tool_gains_and_heights() -> None:
    world, link, c = _calibrate("fit5", FIVE)
    before = landing_errors(world, link, c.cal)  # the three corner keys alone place the sheet
    msg = c.key("F")
    assert msg.startswith("fitted from 5 touches"), msg
    after = landing_errors(world, link, c.cal)
    assert len(after) == 2
    print(f"corners only: height {before[0]:.2f} mm, in plane {before[1]:.2f} mm; "
          f"fitted: {after[0]:.2f} mm, {after[1]:.2f} mm")
    print(msg)
    assert before[0] > 1.0  # what a three-corner calibration leaves (it cannot see gains or tool)
    assert after[0] <= 0.5 and after[1] <= 1.0
    assert "mm" in msg and "residual" in msg
    link.ser.close()  # type: ignore[attr-defined]
    protocol_sim.forget("fit5")


def test_fit_needs_four_touches_and_recovers_a_known_arm() -> None:
    cal = calib.Calibration()
    with pytest.raises(ValueError, match="at least 4"):
        fit_touches(cal, [Touch((90,) * 6, (0, 0))] * 3, 200, 200)
    true = ArmErrors(gain=(1.0, 1.04, 0.97, 1.0), tool_mm=-12.0).true_cal(cal)
    sheet = place(cal, Canvas(200.0, 1.0))
    touches = []
    for u, v in [(0, 0), (200, 0), (0, 200), (200, 200), (100, 100), (100, 10), (190, 100), (10, 100)]:
        ik = kinematics.inverse(true, sheet.to_robot(np.array([u, v]))[None])
        touches.append(Touch(tuple(ik.servo[0]), (u, v)))
    fit = fit_touches(cal, touches, 200, 200)
    assert fit.cal.arm.tool_mm == pytest.approx(138.0, abs=1.0)
    assert fit.cal.joints["shoulder"].gain == pytest.approx(1.04, abs=0.005)
    assert fit.residual_mm.max() < 0.05


def test_version_1_calibrations_still_load_and_fits_round_trip(tmp_path) -> None:  # noqa: ANN001
    doc = calib.Calibration().to_dict()
    doc["version"] = 1
    for j in doc["joints"].values():
        del j["gain"], j["backlash_deg"]
    del doc["brush_mm"], doc["paper"]["height_map"]
    old = calib.from_dict(doc)
    assert old.joints["shoulder"].gain == 1.0 and old.paper.height_map == ()
    cal = calib.Calibration()
    joints = dict(cal.joints, elbow=calib.JointCal(1.5, -1, 0.96, 0.0), base=calib.JointCal(0.0, 1, 1.0, 0.2))
    fitted = cal.replaced(joints=joints, paper=calib.Paper(height_map=((0.0, 0.0, 0.3), (200.0, 200.0, -0.2))))
    path = calib.save(fitted, tmp_path / "braccio.json")
    assert calib.load(path) == fitted
    with pytest.raises(Exception, match="gain"):
        calib.from_dict({**fitted.to_dict(), "joints": {"elbow": {"gain": 3.0}}})


def test_painting_on_an_arm_with_errors_after_touch_calibration(tmp_path, monkeypatch) -> None:  # noqa: ANN001
    """The whole way a user goes: touch five marks, fit, save; paint a plan on the arm with its
    errors, the cable pulled twice and the simulated pots emptied each time (resume re-confirms
    them). The painting must match the planned render, every segment in its stroke's colour."""
    from brushbot.core import strokes_file
    from brushbot.render.export import render_painting
    from test_robot_sim import example, run_until_done

    monkeypatch.setenv("BRUSHBOT_STATE_DIR", str(tmp_path / "state"))
    monkeypatch.setenv("BRUSHBOT_CONFIG_DIR", str(tmp_path / "config"))
    world, link, c = _calibrate("paint-err", FIVE, FAR_PAPER)
    c.key("F")
    c.finish()
    link.ser.close()  # type: ignore[attr-defined]
    cal_path = calib.save(c.cal, tmp_path / "fitted.json")
    strokes = tmp_path / "strokes.json"
    strokes_file.save(example(), strokes)
    protocol_sim.forget("paint-err")
    world = World(cal=calib.Calibration(paper=FAR_PAPER), errors=ArmErrors.typical(), true_paper=FAR_PAPER,
                  px_per_mm=2.0)
    from brushbot.robot.sim.faults import Faults

    protocol_sim.register("paint-err", world, Faults(disconnect={400, 1100}))
    runs, job = run_until_done(strokes, "paint-err", cal=cal_path, forget_pots=True)
    assert runs == 3
    img = world.canvas_image(job.painting.canvas)
    ref = render_painting(job.painting, img.shape[1])
    a, b = img.min(axis=2) < 250, ref.min(axis=2) < 250
    iou = float((a & b).sum() / (a | b).sum())
    wrong = _wrong_colours(world, job)
    print(f"IoU {iou:.3f}; segments in the wrong colour {wrong[0]} of {wrong[1]}")
    assert iou >= 0.95 and wrong[0] == 0
    protocol_sim.forget("paint-err")


def _wrong_colours(world: World, job: object) -> tuple[int, int]:
    """Planned painting segments (canvas mm) matched to the simulated arm's painted movements
    (true sheet mm, within 1 mm): how many were painted in another colour than their stroke's."""
    plan, painting = job.plan, job.painting  # type: ignore[attr-defined]
    pl = place(job.cal, painting.canvas)  # type: ignore[attr-defined]
    shift = np.array([(world.paper.width_mm - painting.canvas.width_mm) / 2,
                      (world.paper.height_mm - painting.canvas.height_mm) / 2])
    moves = [m for m in world.moves if m.complete]
    ms, me = np.array([m.start for m in moves]), np.array([m.end for m in moves])
    wrong = total = 0
    for u in plan.units:
        if u.kind != "stroke":
            continue
        for k in range(u.start + 1, u.end):
            if plan.steps[k].kind != "paint":
                continue
            a = pl.to_canvas(np.array(plan.steps[k - 1].tip)) + shift
            b = pl.to_canvas(np.array(plan.steps[k].tip)) + shift
            hit = (np.linalg.norm(ms - a, axis=1) < 1.0) & (np.linalg.norm(me - b, axis=1) < 1.0)
            total += 1
            assert hit.any(), f"planned segment {k} was never painted"
            wrong += any(moves[i].color != plan.colors[u.color] for i in np.nonzero(hit)[0])
    return wrong, total
