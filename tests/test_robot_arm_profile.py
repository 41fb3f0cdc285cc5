"""The arm as a planner sees it: the canvas for a photo's aspect, brushes, seconds per stroke."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from brushbot.core.brush import Canvas
from brushbot.robot.arm_profile import (
    arm_estimate,
    arm_profile,
    fitting_sheet,
    load_or_builtin,
    reachable_strokes,
    synthetic_pass,
)
from brushbot.robot.calibration import Calibration
from brushbot.robot.estimate import HUMAN_S
from brushbot.robot.reach import canvas_reachable


def test_square_and_portrait_photos_get_a_canvas_that_fits_the_sheet() -> None:
    cal = Calibration()
    p = arm_profile(cal, 1.0, 10)
    assert p.sheet_mm == (200.0, 200.0) and p.brushes_mm == (10.0, 5.0, 2.5)
    assert all(s > 0 for s in p.stroke_s) and p.stroke_s[0] > p.stroke_s[-1]  # a wide stroke is longer
    assert p.fixed_s > 10 * HUMAN_S["mix"]
    assert arm_profile(cal, 1.5, 10).sheet_mm == (133.3, 200.0)  # portrait: the sheet's height limits
    assert fitting_sheet(cal, 0.5) == (200.0, 100.0)


def test_a_longer_tool_shrinks_the_canvas_to_what_every_brush_reaches() -> None:
    cal = Calibration()
    long_tool = replace(cal, arm=replace(cal.arm, tool_mm=230.0))
    assert canvas_reachable(long_tool, Canvas(200.0, 1.0)) < 1.0  # the default sheet is not all reachable
    w, h = fitting_sheet(long_tool, 1.0)
    assert 40 <= w < 200 and w == h
    assert canvas_reachable(long_tool, Canvas(w, 1.0)) == 1.0
    plan = synthetic_pass(Canvas(w, 1.0), 10.0, 4)
    assert reachable_strokes(plan, long_tool).all()


def test_predicted_seconds_agree_with_the_compiled_plan() -> None:
    cal = Calibration()
    prof = arm_profile(cal, 1.0, 6)
    canvas = Canvas(*prof.sheet_mm[:1], 1.0)
    for k, w in enumerate(prof.brushes_mm):
        plan = synthetic_pass(canvas, w, 6, n=120, seed=5)
        est = arm_estimate(plan, cal)
        per = sum(est.split_s[s] for s in ("painting", "travel", "dips", "cleans")) / est.strokes
        assert per == pytest.approx(prof.stroke_s[k], rel=0.35), (w, per, prof.stroke_s[k])
        assert est.strokes_per_brush == {w: 120}
    assert np.isclose(prof.seconds((1, 0, 0)), prof.fixed_s + prof.stroke_s[0])


def test_load_or_builtin_without_a_saved_calibration(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("BRUSHBOT_CONFIG_DIR", str(tmp_path))
    assert load_or_builtin() == Calibration()
