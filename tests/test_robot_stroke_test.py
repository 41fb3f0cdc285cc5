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
from brushbot.robot.camera import stroke_fit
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
    # and that is the paint model's curve at the depths the tip really reached (servo ticks)
    truth = PaintModel().width_mm(np.asarray(model.press_mm) + TOUCH_MM)
    assert np.abs(np.subtract(model.width_mm, truth)).max() <= 0.3, (model.width_mm, truth)
    capacity, p = world.capacity_mm, PaintModel()
    assert abs(model.run_out_mm - capacity * (1 - 0.9 * p.skip_below)) <= 15.0  # a bin and a half (10 mm bins)
    cal = calib.load()
    assert cal.brush_mm == 8 and cal.paint_budget_mm == model.run_out_mm
    # the press saved is the one to command: the arm reaches deeper by what the test sheet showed
    assert abs(float(model.width_at(cal.press_mm + model.deeper_mm)) - 8.0) < 0.05
    assert "one dip covers" in r.output
    protocol_sim.forget("st")


def test_the_reached_depth_wanders_on_servo_ticks_around_the_commanded_one() -> None:
    sheet = stroke_test.layout(calib.Calibration())
    for depth, reached in zip(sheet.depths, sheet.reached, strict=True):
        x, press = reached[:, 0], reached[:, 2]
        inside = (x > stroke_test.PRESS_X[0] + 10) & (x < stroke_test.PRESS_X[1] - 10)
        assert abs(float(np.median(press[inside])) - depth) < 0.15
        assert np.ptp(press[inside]) > 0.1  # whole ticks of 0.05°: not the commanded depth throughout


def test_a_width_belongs_to_the_deepest_footprints_near_it() -> None:
    x = np.linspace(0.0, 60.0, 6001)
    flat = np.stack([x, np.zeros_like(x), np.full_like(x, 1.0)], axis=1)
    curve = (np.array([0.0, 2.0]), np.array([2.0, 10.0]))  # 4 mm of width per mm of press
    assert stroke_fit.pressed(flat, (20.0, 40.0), curve, 5.0) == pytest.approx(1.0, abs=0.01)
    bumps = flat.copy()
    bumps[:, 2] += 0.2 * (np.floor(x) % 2 == 0)  # 1 mm of every 2 mm pressed 0.2 mm deeper
    assert stroke_fit.pressed(bumps, (20.0, 40.0), curve, 5.0) == pytest.approx(1.2, abs=0.02)
