"""`brushbot paint PHOTO --arm`: a plan for the arm's sheet, brushes and time budget, which
`robot run` paints as is (landscape and portrait photos, with the built-in arm or a saved one)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from brushbot.arm_plan import FIT, MIN_PASS, ArmBudget, brush_passes
from brushbot.cli.app import get_app
from brushbot.cli.errors import run_guarded
from brushbot.core import strokes_file
from brushbot.core.errors import InputError
from brushbot.core.image_io import save_png
from brushbot.robot.arm_profile import ArmProfile
from brushbot.robot.sim import protocol_sim
from test_robot_sim import _app

PROFILE = ArmProfile(sheet_mm=(200.0, 200.0), brushes_mm=(10.0, 5.0, 2.5), stroke_s=(4.0, 2.5, 2.0), fixed_s=600.0)


def test_the_budget_after_the_prompts_is_split_over_the_brushes_by_their_price():
    passes = brush_passes(PROFILE, ArmBudget(minutes=60))
    assert [p.width for p in passes] == [0.05, 0.025, 0.0125]
    left = 3600 - 600
    assert [p.strokes for p in passes] == [int(left * 0.5 / 4.0), int(left * 0.3 / 2.5), int(left * 0.2 / 2.0)]
    assert PROFILE.seconds(tuple(p.strokes for p in passes)) == pytest.approx(3600, abs=5)
    more = brush_passes(PROFILE, ArmBudget(minutes=120))
    assert all(b.strokes > 2 * a.strokes for a, b in zip(passes, more, strict=True))


def test_a_short_budget_leaves_the_finest_brushes_out():
    short = brush_passes(PROFILE, ArmBudget(minutes=22))  # 720 s of strokes
    assert [p.width for p in short] == [0.05, 0.025]  # 0.2 of 720 s buys 72 strokes of 2.5 mm: too few
    assert all(p.strokes >= MIN_PASS for p in short)
    shortest = brush_passes(PROFILE, ArmBudget(minutes=12))
    assert [p.width for p in shortest] == [0.05] and shortest[0].strokes == int(120 / 4.0)


def test_a_budget_the_prompts_alone_use_up_is_refused_with_what_would_do():
    with pytest.raises(InputError, match="--minutes 11 or more"):
        brush_passes(PROFILE, ArmBudget(minutes=8))


def _photo(path: Path, h: int, w: int) -> Path:
    rng = np.random.default_rng(1)
    img = np.kron(rng.random((h // 16, w // 16, 3)), np.ones((16, 16, 1)))
    yy, xx = np.mgrid[:h, :w]
    img[((yy - h / 2) ** 2 + (xx - w / 2) ** 2) < (min(h, w) / 4) ** 2] = (0.9, 0.6, 0.5)
    save_png(path, (img * 255).astype(np.uint8))
    return path


@pytest.fixture()
def env(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("BRUSHBOT_STATE_DIR", str(tmp_path / "state"))
    monkeypatch.setenv("BRUSHBOT_CONFIG_DIR", str(tmp_path / "config"))
    return tmp_path


@pytest.mark.slow
@pytest.mark.parametrize(("h", "w", "sheet"), [(192, 288, (200.0, 133.3)), (288, 192, (133.3, 200.0))])
def test_paint_arm_then_robot_run_paints_landscape_and_portrait(env: Path, h: int, w: int,
                                                                 sheet: tuple[float, float], capsys) -> None:  # noqa: ANN001
    photo = _photo(env / "photo.png", h, w)
    code = run_guarded(get_app(), ["paint", str(photo), "--arm", "--minutes", "20", "--size", "96", "-k", "3",
                                   "-o", str(env / "plan"), "--json", "-q"])
    out = capsys.readouterr()
    assert code == 0, out.err
    plan = strokes_file.load(env / "plan" / "strokes.json")
    assert (round(plan.canvas.width_mm, 1), round(plan.canvas.height_mm, 1)) == pytest.approx(sheet, abs=1.0)
    widths = sorted({round(float(v) * plan.canvas.width_mm, 2) for v in plan.widths}, reverse=True)
    assert widths == [10.0, 5.0, 2.5]
    assert abs(json.loads(out.out)["arm"]["job_s"] - 1200) <= FIT * 1200  # the budget, prompts included
    r = CliRunner().invoke(_app(), ["robot", "run", str(env / "plan" / "strokes.json"), "--port",
                               f"sim://arm{h}?png={env / 'sheet.png'}", "--yes"])
    assert r.exit_code == 0, r.output
    assert f"done: {len(plan)} strokes painted" in r.output
    protocol_sim.forget(f"arm{h}")


def test_arm_refuses_the_options_it_plans_itself(env: Path, capsys) -> None:  # noqa: ANN001
    photo = _photo(env / "photo.png", 64, 64)
    assert run_guarded(get_app(), ["paint", str(photo), "--arm", "--tiles", "3", "-o", str(env / "a")]) == 2
    assert "drop --tiles" in capsys.readouterr().err
    assert run_guarded(get_app(), ["paint", str(photo), "--minutes", "30", "-o", str(env / "b")]) == 2
    assert "--arm" in capsys.readouterr().err
    assert not (env / "a").exists() and not (env / "b").exists()
