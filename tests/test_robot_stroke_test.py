"""`robot stroke-test` on the simulator with its paint model: the brush's width against press depth
and how far one dip goes are measured from the photographed test sheet, and --save puts them in
the calibration the compiler uses."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from brushbot.robot import calibration as calib
from brushbot.robot import stroke_test
from brushbot.robot.camera.stroke_fit import StrokeModel, fit
from brushbot.robot.sim import protocol_sim
from brushbot.robot.sim.paint_model import PaintModel
from brushbot.robot.sim.world import TOUCH_MM
from test_robot_sim import _app


def test_stroke_test_measures_the_simulated_brush(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("BRUSHBOT_STATE_DIR", str(tmp_path / "state"))
    monkeypatch.setenv("BRUSHBOT_CONFIG_DIR", str(tmp_path / "config"))
    r = CliRunner().invoke(_app(), ["robot", "stroke-test", "--port", "sim://st?paint=real&px_per_mm=5",
                                    "--camera", "simcam://st", "--save", "--width", "8"])
    assert r.exit_code == 0, r.output
    model = StrokeModel.load(tmp_path / "config" / "stroke-model.json")
    world = protocol_sim.entry("st")["world"]
    on_sheet = fit(world.image.astype(np.float32) / 255.0, world.px_per_mm, stroke_test.layout(calib.Calibration()))
    # the camera reads what the simulated arm painted
    assert np.abs(np.subtract(model.width_mm, on_sheet.width_mm)).max() <= 0.3, (model.width_mm, on_sheet.width_mm)
    # and that is the paint model's curve, give or take how deep the arm's tip really went (≤ 0.2 mm)
    truth = PaintModel().width_mm(np.asarray(model.press_mm) + TOUCH_MM)
    assert np.abs(np.subtract(model.width_mm, truth)).max() <= 0.6, (model.width_mm, truth)
    capacity, p = world.capacity_mm, PaintModel()
    assert abs(model.run_out_mm - capacity * (1 - 0.9 * p.skip_below)) <= 15.0  # a bin and a half (10 mm bins)
    cal = calib.load()
    assert cal.brush_mm == 8 and cal.paint_budget_mm == model.run_out_mm
    assert abs(float(model.width_at(cal.press_mm)) - 8.0) < 0.05
    assert "one dip covers" in r.output
    protocol_sim.forget("st")
