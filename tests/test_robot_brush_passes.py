"""A coarse-to-fine plan on the arm: brush passes, one brush change each, pots over the whole job,
every prompt announced, and the whole job painted on the simulator with --yes (and resumed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from brushbot.core import strokes_file
from brushbot.core.brush import Brush, Canvas
from brushbot.core.painting import Painting, PaletteColor
from brushbot.robot.calibration import Calibration
from brushbot.robot.compiler import CompileOptions, compile_plan
from brushbot.robot.estimate import estimate
from brushbot.robot.job import prepare
from brushbot.robot.sim import protocol_sim
from test_robot_sim import _app

WIDTHS = (10.0, 5.0, 2.5)


def three_brushes(n: int = 24, n_colors: int = 8, seed: int = 4) -> Painting:
    """``n`` strokes per brush, widest first, each shorter than the last, in ``n_colors`` paints."""
    rng = np.random.default_rng(seed)
    ctrl, widths = [], []
    for w in WIDTHS:
        p0 = rng.uniform(0.1, 0.9, (n, 1, 2))
        ctrl.append(np.concatenate([p0, p0 + rng.normal(0, w / 200.0 * 2, (n, 2, 2))], 1).clip(0.05, 0.95))
        widths.append(np.full(n, w / 200.0))
    pal = [PaletteColor(tuple(rng.random(3)), 1 / n_colors) for _ in range(n_colors)]
    col = rng.integers(0, n_colors, 3 * n)
    return Painting.from_arrays(Canvas(200.0, 1.0), Brush(width=0.05, max_length=0.5), np.concatenate(ctrl),
                                np.array([pal[c].rgb for c in col]), color=col, palette=pal,
                                widths=np.concatenate(widths), meta={"source": "photo.jpg"})


def test_passes_go_coarse_to_fine_with_one_brush_change_each() -> None:
    p = three_brushes()
    plan = compile_plan(p, Calibration())
    passes = [plan.brushes[u.brush].width_mm for u in plan.units if u.kind == "stroke"]
    assert passes == sorted(passes, reverse=True)  # all of one brush, then the next
    changes = [plan.prompts[k].brush_mm for k, u in enumerate(plan.units) if u.brush_change]
    assert changes == [5.0, 2.5]  # the calibrated 10 mm brush is in the gripper to begin with
    e = estimate(plan)
    assert e.brush_changes == 2 and e.strokes_per_brush == {10.0: 24, 5.0: 24, 2.5: 24}
    # the brush is cleaned before it is changed
    for k, u in enumerate(plan.units):
        if u.brush_change:
            before = [v.kind for v in plan.units[:k] if v.kind in ("stroke", "clean")]
            assert before[-1] == "clean"


def test_each_paint_is_mixed_once_and_never_asked_for_after_it_is_emptied() -> None:
    p = three_brushes(n_colors=9)
    cal = Calibration()
    plan = compile_plan(p, cal)
    e = estimate(plan)
    asked = [plan.prompts[k] for k in sorted(plan.prompts) if plan.prompts[k].kind != "brush"]
    mixed = [a.color for a in asked if a.kind == "mix"]
    assert sorted(mixed) == sorted(set(int(c) for c in p.color))  # every paint once
    assert all(a.ml >= 3 and a.recipe for a in asked if a.kind == "mix")
    gone: set[int] = set()
    for k, u in enumerate(plan.units):
        a = plan.prompts.get(k)
        if a is not None and a.kind != "brush":
            assert a.color not in gone
            if a.previous >= 0 and not a.keep:
                gone.add(a.previous)
        if u.kind == "dip":
            assert u.color not in gone
    assert e.prompts == e.mixes + e.restores <= 9 * 3 + e.restores
    # pots over the whole job: the amount asked is the paint the job's strokes and dips use
    area = sum(u.length_mm * plan.brushes[u.brush].width_mm for u in plan.units if u.kind == "stroke"
               and u.color == mixed[0])
    assert plan.ml[mixed[0]] >= area * 0.1 / 1000


def test_the_colour_order_cuts_cleans_and_keeps_the_picture() -> None:
    from brushbot.render.export import render_painting

    p = three_brushes(n=60, n_colors=6)
    cal = Calibration()
    ordered, planned = compile_plan(p, cal), compile_plan(p, cal, CompileOptions(order="plan"))
    assert sum(ordered.stats["cleans"].values()) < 0.7 * sum(planned.stats["cleans"].values())
    o = np.asarray(ordered.order)
    painted = Painting.from_arrays(p.canvas, p.brush, p.ctrl[o], p.rgb[o], color=p.color[o],
                                   palette=p.palette, widths=np.asarray(p.widths)[o])
    a = render_painting(painted, 400).astype(np.int16)
    b = render_painting(p, 400).astype(np.int16)
    assert np.abs(a - b).max() <= 2  # occlusion kept: the same picture


def test_the_order_prefers_paints_in_pots_and_a_stop_sees_to_several_pots() -> None:
    from brushbot.render.export import render_painting

    p = three_brushes(n=80, n_colors=10)
    cal = Calibration()
    before = estimate(compile_plan(p, cal, CompileOptions(pots_weight=0.0, pots_per_stop=1)))
    plan = compile_plan(p, cal)
    now = estimate(plan)
    assert now.restores < before.restores and now.stops < 0.7 * before.stops
    assert now.stops < now.mixes + now.restores  # some stops ask for more than one pot
    o = np.asarray(plan.order)
    painted = Painting.from_arrays(p.canvas, p.brush, p.ctrl[o], p.rgb[o], color=p.color[o],
                                   palette=p.palette, widths=np.asarray(p.widths)[o])
    a = render_painting(painted, 400).astype(np.int16)
    assert np.abs(a - render_painting(p, 400).astype(np.int16)).max() <= 2  # occlusion kept


@pytest.fixture()
def env(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("BRUSHBOT_STATE_DIR", str(tmp_path / "state"))
    monkeypatch.setenv("BRUSHBOT_CONFIG_DIR", str(tmp_path / "config"))
    path = tmp_path / "strokes.json"
    strokes_file.save(three_brushes(), path)
    return path


def test_a_three_brush_plan_paints_end_to_end_on_the_simulator_with_yes(env: Path) -> None:
    png = env.parent / "sheet.png"
    r = CliRunner().invoke(_app(), ["robot", "run", str(env), "--port", f"sim://three?png={png}", "--yes"])
    assert r.exit_code == 0, r.output
    assert "done: 72 strokes painted" in r.output and png.exists()
    assert r.output.count("--yes: done") == len(prepare(env, None, "-", CompileOptions()).plan.prompts)
    assert "put the 5 mm brush in the gripper" in r.output and "prompts" in r.output
    job = prepare(env, None, "-", CompileOptions(), journal_path=env.parent / "j.json")
    arm_s = protocol_sim.entry("three")["fw"].skew  # the simulated arm's clock (its wire in virtual time)
    assert abs(job.est.total_s - arm_s) <= 0.10 * arm_s, (job.est.total_s, arm_s)
    protocol_sim.forget("three")


def test_a_three_brush_job_resumes_after_the_cable_is_pulled(env: Path) -> None:
    runner = CliRunner()
    r = runner.invoke(_app(), ["robot", "run", str(env), "--port", "sim://cut?disconnect=900&reset_on_open=0",
                               "--yes"])
    assert r.exit_code != 0 and "resume" in r.output + str(r.exception)
    r = runner.invoke(_app(), ["robot", "resume", "--yes"])
    assert r.exit_code == 0, r.output
    assert "done: 72 strokes painted" in r.output
    protocol_sim.forget("cut")


@pytest.mark.parametrize("meta, here, command", [
    ({"source": "photo.jpg"}, True, "brushbot paint photo.jpg --arm"),
    ({"source": "photo.jpg"}, False, "brushbot paint PATH/TO/photo.jpg --arm"),
    ({"source": "my photo.jpg", "source_path": "pics/my photo.jpg"}, False, "brushbot paint 'pics/my photo.jpg' --arm"),
    ({}, False, "brushbot paint PHOTO --arm"),
])
def test_a_plan_no_brush_paints_names_the_command_that_makes_one(env: Path, monkeypatch: pytest.MonkeyPatch,
                                                                 meta: dict, here: bool, command: str) -> None:
    monkeypatch.chdir(env.parent)
    if here:
        (env.parent / meta["source"]).write_bytes(b"")
    p = three_brushes(n=4)
    fine = Painting.from_arrays(p.canvas, p.brush, p.ctrl, p.rgb, color=p.color, palette=p.palette,
                                widths=np.full(len(p), 1.0 / 200.0), meta=meta)
    path = env.parent / "fine.json"
    strokes_file.save(fine, path)
    r = CliRunner().invoke(_app(), ["robot", "estimate", str(path)])
    assert r.exit_code == 0 and command in r.output.replace("\n", "")
    r = CliRunner().invoke(_app(), ["robot", "run", str(path), "--port", "sim://", "--yes"])
    assert r.exit_code != 0 and command in str(r.exception)


def test_a_job_stopped_at_a_brush_change_asks_for_the_brush_again_on_resume(env: Path) -> None:
    strokes_file.save(three_brushes(n=6), env)  # the resume paints them all: 6 a brush show it as well as 24
    plan = prepare(env, None, "-", CompileOptions(), journal_path=env.parent / "j.json").plan
    first = min(k for k, p in plan.prompts.items() if p.kind == "brush")
    before = sum(1 for k in plan.prompts if k < first)
    runner = CliRunner()
    r = runner.invoke(_app(), ["robot", "run", str(env), "--port", "sim://stop"], input="\n" * before)
    assert r.exit_code == 130, r.output  # end of input at the brush change: stopped there
    assert "put the 5 mm brush in the gripper, then press Enter" in r.output
    r = runner.invoke(_app(), ["robot", "resume", "--yes"])
    assert r.exit_code == 0, r.output
    assert "put the 5 mm brush in the gripper, then press Enter" in r.output
    protocol_sim.forget("stop")


def test_the_simulated_sheet_is_painted_with_the_brush_in_the_gripper(env: Path) -> None:
    """After each brush change the simulator paints with the new brush (it kept the calibrated
    10 mm brush for the whole job before, so a 2.5 mm pass came out four times too wide)."""
    import cv2

    ctrl = np.array([[[0.2, 0.3], [0.5, 0.3], [0.8, 0.3]], [[0.2, 0.7], [0.5, 0.7], [0.8, 0.7]]])
    pal = [PaletteColor((0.1, 0.1, 0.6), 0.5), PaletteColor((0.6, 0.1, 0.1), 0.5)]
    p = Painting.from_arrays(Canvas(200.0, 1.0), Brush(width=0.05, max_length=0.5), ctrl,
                             np.array([pal[0].rgb, pal[1].rgb]), color=np.array([0, 1]), palette=pal,
                             widths=np.array([10.0, 2.5]) / 200.0)
    path = env.parent / "two.json"
    strokes_file.save(p, path)
    png = env.parent / "two.png"
    r = CliRunner().invoke(_app(), ["robot", "run", str(path), "--port", f"sim://two?png={png}", "--yes"])
    assert r.exit_code == 0, r.output
    sheet = cv2.imread(str(png))
    px_per_mm = sheet.shape[1] / 200.0
    column = sheet[:, sheet.shape[1] // 2].astype(int)
    painted = np.flatnonzero(column.sum(1) < 600)  # not white paper
    top, bottom = painted[painted < sheet.shape[0] // 2], painted[painted >= sheet.shape[0] // 2]
    assert abs(len(top) / px_per_mm - 10.0) < 1.5
    assert abs(len(bottom) / px_per_mm - 2.5) <= 1.5  # a 2 px/mm raster rounds a 5 px line out to 7
    protocol_sim.forget("two")
