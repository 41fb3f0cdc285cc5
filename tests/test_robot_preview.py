"""The dry-run preview paints on the arm the calibration describes: its measured play and its
sheet's height map included, so a good calibration previews as the plan's render."""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import pytest

from brushbot.core import strokes_file
from brushbot.render.export import render_painting
from brushbot.robot import calibration as calib
from brushbot.robot.calibration_run import Calibrator
from brushbot.robot.compiler import CompileOptions
from brushbot.robot.job import connect, prepare
from brushbot.robot.sim import protocol_sim
from brushbot.robot.sim.arm_errors import ArmErrors
from brushbot.robot.sim.preview import preview
from brushbot.robot.sim.world import World
from sim_touch import touch_session
from test_robot_sim import example

PAPER = calib.Paper((330.0, 100.0, 0.0), (330.0, -100.0, 0.0), (130.0, 100.0, 0.0))


@pytest.mark.slow
def test_a_fitted_calibration_previews_as_planned(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("BRUSHBOT_STATE_DIR", str(tmp_path / "state"))
    monkeypatch.setenv("BRUSHBOT_CONFIG_DIR", str(tmp_path / "config"))
    nominal = calib.Calibration(paper=PAPER)
    world = World(cal=nominal, errors=ArmErrors.typical(), true_paper=PAPER)
    protocol_sim.register("prev-cal", world)
    link = connect("sim://prev-cal")
    c = Calibrator(nominal, link)
    touch_session(c, world, "tybncFeeeeF")
    link.ser.close()
    protocol_sim.forget("prev-cal")
    assert c.cal.joints["base"].backlash_deg > 0.1 and c.cal.paper.height_map  # what the preview must model
    cal_path = calib.save(c.cal, tmp_path / "fitted.json")
    painting = example()
    strokes_file.save(painting, tmp_path / "strokes.json")
    job = prepare(tmp_path / "strokes.json", cal_path, "-", CompileOptions(), journal_path=os.devnull)
    png = preview(job, tmp_path / "preview.png")
    img = cv2.cvtColor(cv2.imread(str(png)), cv2.COLOR_BGR2RGB)
    px = img.shape[1] / c.cal.paper.width_mm
    w = int(round(painting.canvas.width_mm * px))
    x0, y0 = (img.shape[1] - w) // 2, (img.shape[0] - w) // 2
    img = img[y0:y0 + w, x0:x0 + w]
    ref = render_painting(painting, w)
    a, b = img.min(axis=2) < 250, ref.min(axis=2) < 250
    iou = float((a & b).sum() / (a | b).sum())
    print(f"preview IoU {iou:.3f}")
    assert iou >= 0.97
