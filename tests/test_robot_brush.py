"""The arm's one brush against the plan's stroke widths, and what the human is asked to mix."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from brushbot.core import strokes_file
from brushbot.core.brush import Brush, Canvas
from brushbot.core.painting import Painting, PaletteColor
from brushbot.robot import calibration as calib
from brushbot.robot.brush_check import check_brush, widths_mm
from brushbot.robot.compiler import CompileOptions
from brushbot.robot.errors import UnreachableError
from brushbot.robot.estimate import paint_ml
from brushbot.robot.job import connect, prepare
from brushbot.robot.runner import Runner
from brushbot.robot.sim import protocol_sim
from brushbot.robot.sim.world import World
from test_robot_sim import AutoUI, _app


def plan(n: int, n_colors: int, brush_mm: float = 10.0, seed: int = 2) -> Painting:
    rng = np.random.default_rng(seed)
    p0 = rng.uniform(0.15, 0.85, (n, 1, 2))
    ctrl = np.concatenate([p0, p0 + rng.normal(0, 0.08, (n, 2, 2))], 1).clip(0.05, 0.95)
    pal = [PaletteColor(tuple(rng.random(3)), 1 / n_colors) for _ in range(n_colors)]
    col = np.arange(n) % n_colors
    return Painting.from_arrays(Canvas(200.0, 1.0), Brush(width=brush_mm / 200.0), ctrl,
                                np.array([pal[c].rgb for c in col]), color=col, palette=pal)


def test_a_plan_for_another_brush_is_refused_in_one_line() -> None:
    fine = plan(12, 2, brush_mm=1.0)
    assert widths_mm(fine) == [(1.0, 12)]
    with pytest.raises(UnreachableError) as exc:
        check_brush(fine, calib.Calibration())
    msg = str(exc.value)
    assert "\n" not in msg and "12 of 12 strokes need a 1 mm brush" in msg and "paint 10, 5, 2.5 mm" in msg
    assert "brushbot paint PHOTO --arm" in msg  # the command that makes a plan it can paint
    check_brush(fine, calib.Calibration(brush_mm=1.0))
    check_brush(plan(12, 2), calib.Calibration())  # the brush the plan was made for
    check_brush(plan(12, 2, brush_mm=2.5), calib.Calibration())  # a built-in finer brush


@pytest.fixture()
def env(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("BRUSHBOT_STATE_DIR", str(tmp_path / "state"))
    monkeypatch.setenv("BRUSHBOT_CONFIG_DIR", str(tmp_path / "config"))
    return tmp_path


def test_cli_refuses_before_moving_and_estimate_warns(env: Path) -> None:
    path = env / "fine.json"
    strokes_file.save(plan(12, 2, brush_mm=1.0), path)
    r = CliRunner().invoke(_app(), ["robot", "run", str(path), "--dry-run"])
    assert isinstance(r.exception, UnreachableError) and "1 mm brush" in str(r.exception)
    r = CliRunner().invoke(_app(), ["robot", "estimate", str(path)])
    assert r.exit_code == 0 and "warning" in r.output and "brush" in r.output


def test_more_colours_than_pots_empty_a_pot_first_with_amounts(env: Path) -> None:
    p = plan(16, 8)
    path = env / "eight.json"
    strokes_file.save(p, path)
    job = prepare(path, None, "sim://mix", CompileOptions())
    cal = job.cal
    assert job.est.prompts > len(cal.pots) == 6  # 8 colours, 6 pots: refills
    r = CliRunner().invoke(_app(), ["robot", "estimate", str(path)])
    assert f"{job.est.prompts} at {job.est.stops} stops: 8 paints mixed once each" in r.output and " ml" in r.output
    protocol_sim.register("mix", World())
    link = connect("sim://mix")
    ui = AutoUI(link.ser)
    Runner(job.plan, job.painting, cal, job.opts, link, job.journal, ui, job.est.step_s).run()
    link.ser.close()
    assert len(ui.asked) == job.est.prompts
    first, later = ui.asked[:6], ui.asked[6:]
    assert all(prev is None for *_, prev in first)  # empty pots to begin with
    assert later and all(prev is not None for *_, prev in later)  # "empty and rinse pot N first"
    assert all(ml >= 3 for _, _, ml, _ in ui.asked)
    length = sum(u.length_mm for u in job.plan.units if u.kind == "stroke" and u.color == 0)
    assert ui.asked[0][2] == paint_ml(length, job.plan.stats["dips"][0], cal.brush_mm)
    protocol_sim.forget("mix")


def test_a_real_port_without_calibration_asks_first(env: Path) -> None:
    path = env / "p.json"
    strokes_file.save(plan(4, 1), path)
    port = env / "ttyACM0"  # stands for a port that exists; answering no, nothing opens it
    port.write_text("")
    r = CliRunner().invoke(_app(), ["robot", "run", str(path), "--port", str(port)], input="n\n")
    assert r.exit_code == 2 and "built-in defaults" in r.output and "nothing moved" in r.output
