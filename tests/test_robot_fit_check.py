"""A mistouched mark is named and its fit refused; a fit no Braccio can have is never saved; a
calibration that cannot be read never locks the user out of calibrating again."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from brushbot.robot import calibration as calib
from brushbot.robot.calibration_run import EDGE_MIDDLES, Calibrator
from brushbot.robot.fit_check import implausible
from brushbot.robot.job import connect
from brushbot.robot.sim import protocol_sim
from brushbot.robot.sim.arm_errors import ArmErrors
from brushbot.robot.sim.world import World
from sim_touch import touch_mark, touch_session

#: The default sheet 10 mm farther out, its far edge 2 mm up (a tilted board).
PAPER = calib.Paper((330.0, 100.0, 0.0), (330.0, -100.0, 0.0), (130.0, 100.0, 0.0))
TILTED = replace(PAPER, tl=(330.0, 100.0, 2.0), tr=(330.0, -100.0, 2.0))
#: Near marks first (the uncalibrated model cannot reach the far corners), fit, far corners.
KEYS = "bnceeeeFty"


def _touch_all(name: str, keys: str, bad: int | None = None,
               off: tuple[float, float] = (10.0, 0.0), errors: ArmErrors | None = None,
               true_paper: calib.Paper = TILTED) -> tuple[World, object, Calibrator]:
    """Calibrate an arm with errors the fit does not model; touch number ``bad`` lands ``off`` mm
    beside its mark."""
    nominal = calib.Calibration(paper=PAPER)
    world = World(cal=nominal, errors=errors or ArmErrors.unmodelled(), true_paper=true_paper)
    protocol_sim.register(name, world)
    link = connect(f"sim://{name}")
    c = Calibrator(nominal, link)
    touch_session(c, world, keys, bad, off)
    return world, link, c


def _close(name: str, link: object) -> None:
    link.ser.close()  # type: ignore[attr-defined]
    protocol_sim.forget(name)


@pytest.mark.slow
def test_a_mark_touched_10_mm_off_is_named_and_nothing_is_saved() -> None:
    world, link, c = _touch_all("bad", KEYS, bad=1)  # the bottom-right corner
    before = c.cal
    msg = c.key("F")
    print(msg)
    assert "mark 2 (bottom-right corner, key n) is 10 mm off: touch it again" in msg
    assert c.cal == before  # the fit was not used
    assert c.key("q").startswith("not saved") and not c.done
    w, h = c.sheet_mm
    touch_mark(c, world, (w, h))  # touched again, properly
    c.key("n")
    msg = c.key("F")
    assert msg.startswith("fitted from"), msg  # (the refused first fit left a far corner out of reach)
    assert "mark residuals: 1 bottom-left corner, key b" in msg
    c.key("q")
    assert c.done and c.save
    _close("bad", link)


@pytest.mark.slow
def test_every_mark_is_checked_against_the_others() -> None:
    """A good calibration is accepted; a bad edge middle is named, and key e goes back to it."""
    _, link, c = _touch_all("good", KEYS)
    msg = c.key("F")
    assert msg.startswith("fitted from 9 touches") and "unchecked" not in msg, msg
    _close("good", link)
    _, link, c = _touch_all("bad-edge", KEYS, bad=4, off=(0.0, 10.0))
    msg = c.key("F")
    assert "mark 5" in msg and "edge middle" in msg and "10 mm off" in msg, msg
    assert list(c.touches)[4][:2] == EDGE_MIDDLES[c.edge_i % 4]
    _close("bad-edge", link)


def test_five_marks_fit_but_say_they_are_unchecked() -> None:
    _, link, c = _touch_all("five", "tybnc", errors=ArmErrors.typical(), true_paper=PAPER)
    msg = c.key("F")
    assert msg.startswith("fitted from 5 touches") and "unchecked: 5 marks cannot reveal a bad touch" in msg, msg
    _close("five", link)


def test_a_fit_no_braccio_can_have_is_refused() -> None:
    cal = calib.Calibration()
    j = dict(cal.joints, base=replace(cal.joints["base"], gain=0.10))
    assert "base servo's gain came out 0.10" in implausible(cal, replace(cal, joints=j))
    long = replace(cal, arm=replace(cal.arm, tool_mm=2290.0))
    assert "brush came out 2290 mm" in implausible(cal, long)
    assert "forearm_mm" in implausible(cal, replace(cal, arm=replace(cal.arm, forearm_mm=140.0)))
    assert implausible(cal, cal) == ""


def test_calibrate_runs_whatever_is_saved_and_can_start_over(tmp_path: Path,
                                                              monkeypatch: pytest.MonkeyPatch) -> None:
    from typer.testing import CliRunner

    from brushbot.cli import robot_calibrate, robot_cmd

    monkeypatch.setenv("BRUSHBOT_CONFIG_DIR", str(tmp_path))
    doc = calib.Calibration().to_dict()
    doc["joints"]["base"]["gain"] = 0.10  # what a mistouched fit once saved
    calib.default_path().write_text(json.dumps(doc))
    protocol_sim.register("locked", World(), reset_on_open=False)
    monkeypatch.setattr(robot_calibrate, "_read_key", iter("wq").__next__)
    r = CliRunner().invoke(robot_cmd.robot_app, ["calibrate", "--port", "sim://locked"])
    assert r.exit_code == 0, r.output
    out = " ".join(r.output.split())  # (rich wraps long lines)
    assert "cannot be used" in out and "gain must be between" in out and "parked" in out
    assert calib.load() == calib.Calibration()  # q saved the defaults it started from
    moved = calib.Calibration(press_mm=2.5)
    calib.save(moved)
    monkeypatch.setattr(robot_calibrate, "_read_key", iter("q").__next__)
    r = CliRunner().invoke(robot_cmd.robot_app, ["calibrate", "--port", "sim://locked", "--fresh"])
    assert r.exit_code == 0, r.output
    assert calib.load().press_mm == calib.Calibration().press_mm
    protocol_sim.forget("locked")


def test_start_over_forgets_touches_and_fit() -> None:
    world, link, c = _touch_all("over", "bnc")
    assert len(c.touches) == 3
    assert c.key("X").startswith("started over") and not c.touches and c.cal == c.start_cal
    _close("over", link)
    assert np.isfinite(world.last_tip).all()
