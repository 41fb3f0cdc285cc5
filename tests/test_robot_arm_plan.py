"""A plan written the way ``brushbot paint --arm`` writes one (the arm profile's canvas for the
photo's aspect, stroke widths from the brush set) is painted as is; strokes out of reach are not."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from brushbot.core import strokes_file
from brushbot.core.brush import Canvas
from brushbot.core.painting import Painting
from brushbot.robot import calibration as calib
from brushbot.robot.arm_profile import arm_profile, load_or_builtin, reachable_strokes, synthetic_pass
from brushbot.robot.compiler import CompileOptions
from brushbot.robot.errors import UnreachableError
from brushbot.robot.job import prepare
from brushbot.robot.sim import protocol_sim
from test_robot_sim import _app

PAINTS = 6


def arm_plan(canvas: Canvas, brushes_mm: tuple[float, ...], n: int = 16) -> Painting:
    """``n`` strokes of each brush, widest first, spread over the whole canvas, in one palette."""
    passes = [synthetic_pass(canvas, w, PAINTS, n=n, seed=k) for k, w in enumerate(brushes_mm)]
    pal = passes[0].palette
    color = np.concatenate([p.color for p in passes])
    return Painting.from_arrays(canvas, passes[0].brush, np.concatenate([p.ctrl for p in passes]),
                                np.array([pal[c].rgb for c in color]), color=color, palette=pal,
                                widths=np.concatenate([p.widths for p in passes]), meta={"source": "photo.jpg"})


@pytest.fixture()
def env(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("BRUSHBOT_STATE_DIR", str(tmp_path / "state"))
    monkeypatch.setenv("BRUSHBOT_CONFIG_DIR", str(tmp_path / "config"))
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.mark.parametrize("aspect, tool_mm", [(1.5, None), (1.0, 200.0)])
def test_a_plan_on_the_profiles_canvas_paints_end_to_end_and_the_estimate_keeps_time(
        env: Path, aspect: float, tool_mm: float | None) -> None:
    if tool_mm is not None:  # a saved calibration with a long tool; else the built-in arm
        builtin = calib.Calibration()
        calib.save(replace(builtin, arm=replace(builtin.arm, tool_mm=tool_mm)))
    cal = load_or_builtin()
    prof = arm_profile(cal, aspect, PAINTS)
    w, h = prof.sheet_mm
    assert (h > w) == (aspect > 1) and w <= cal.paper.width_mm and h <= cal.paper.height_mm
    painting = arm_plan(Canvas(w, h / w), prof.brushes_mm)
    assert reachable_strokes(painting, cal).all()
    path = env / "strokes.json"
    strokes_file.save(painting, path)
    name = f"arm{aspect:g}"
    r = CliRunner().invoke(_app(), ["robot", "run", str(path), "--port", f"sim://{name}", "--yes"])
    assert r.exit_code == 0, r.output
    assert f"done: {len(painting)} strokes painted" in r.output
    est = prepare(path, None, "-", CompileOptions(), journal_path=env / "j.json").est
    assert est.brush_changes == len(prof.brushes_mm) - 1 and "put the 2.5 mm brush in the gripper" in r.output
    arm_s = protocol_sim.entry(name)["fw"].skew  # the simulated arm's clock (no link delays)
    assert abs(est.total_s - arm_s) <= 0.10 * arm_s, (est.total_s, arm_s)  # the link included
    protocol_sim.forget(name)


def test_strokes_out_of_a_long_tools_reach_are_refused_with_the_count_and_the_fix(env: Path) -> None:
    builtin = calib.Calibration()
    calib.save(replace(builtin, arm=replace(builtin.arm, tool_mm=200.0)))
    cal = load_or_builtin()
    painting = arm_plan(Canvas(cal.paper.width_mm, 1.0), arm_profile(cal, 1.0, PAINTS).brushes_mm, n=40)
    bad = int((~reachable_strokes(painting, cal)).sum())
    assert bad > 0
    path = env / "strokes.json"
    strokes_file.save(painting, path)
    for args in (["estimate", str(path)], ["run", str(path), "--port", "sim://far", "--yes"]):
        r = CliRunner().invoke(_app(), ["robot", *args])
        assert isinstance(r.exception, UnreachableError), r.output
        msg = str(r.exception)
        assert "\n" not in msg and f"cannot reach {bad} strokes" in msg and "nothing was moved" in msg
        assert "move the sheet" in msg and "brushbot paint PATH/TO/photo.jpg --arm" in msg
    assert "done" not in r.output
