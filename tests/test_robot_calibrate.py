"""Calibration jogging without a terminal: keys move the simulated arm and mark positions."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from brushbot.robot import calibration as calib
from brushbot.robot import kinematics
from brushbot.robot.calibration_run import Calibrator, pattern_strokes
from brushbot.robot.job import connect
from brushbot.robot.sim import protocol_sim
from brushbot.robot.sim.world import World


def test_jog_and_mark_then_save(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("BRUSHBOT_CONFIG_DIR", str(tmp_path))
    protocol_sim.register("cal", World())
    link = connect("sim://cal")
    c = Calibrator(calib.Calibration(), link)
    start = c.tip.copy()
    for k in "ww]aff[":  # +2 steps x at 5 mm, step 20 mm, +y 20 mm, down 2 × 20 mm, back to 5 mm
        c.key(k)
    assert np.allclose(c.tip, start + [10.0, 20.0, -40.0])
    st = link.status()
    assert np.linalg.norm(kinematics.forward(c.cal, np.asarray(st.angles)) - c.tip) < 0.5  # the arm is there
    assert "touched mark (0, 0)" in c.key("t")
    assert c.cal.paper.tl == tuple(float(round(v, 2)) for v in c.tip)
    c.key("2")
    c.key("W")
    assert c.cal.pots[1] == c.cal.paper.tl and c.cal.water == c.cal.paper.tl
    assert c.key("f" * 1) and c.key("?").startswith("w/s")
    far = Calibrator(calib.Calibration(), link)
    far.step_i = 4
    msgs = [far.key("w") for _ in range(20)]
    assert any(m.startswith("unreachable") for m in msgs)  # refuses, instead of moving blindly
    c.key("q")
    assert c.done and c.save
    path = calib.save(c.cal)
    assert calib.load() == c.cal and path == calib.default_path()
    link.ser.close()
    protocol_sim.forget("cal")


def test_pattern_strokes_respect_the_length_limit() -> None:
    pat = pattern_strokes(calib.Paper())
    lengths = np.linalg.norm(pat[:, 2] - pat[:, 0], axis=1)
    assert len(pat) >= 6 and lengths.max() <= 100.0


def _tip(link: object, cal: calib.Calibration) -> np.ndarray:
    return kinematics.forward(cal, np.asarray(link.status().angles))  # type: ignore[attr-defined]


def test_calibrate_at_human_pace_then_parks(monkeypatch: pytest.MonkeyPatch) -> None:
    """A minute without a key (on the simulated board's clock), then a key: the arm still moves."""
    protocol_sim.register("slow", World())
    link = connect("sim://slow")
    cal = calib.Calibration()
    c = Calibrator(cal, link)
    before = _tip(link, cal)
    world = protocol_sim.entry("slow")["world"]
    held = world.last_tip.copy()
    protocol_sim.entry("slow")["fw"].skew += 60.0  # the board idles for 60 s
    link.ser.read(0)  # the board's main loop runs (its watchdog would fire here)
    assert not protocol_sim.entry("slow")["fw"].held and np.allclose(world.last_tip, held), \
        "the watchdog lifted the brush while the user was thinking (W 0 not sent, or ignored)"
    assert c.key("w").startswith("tip at"), "the arm refused a key after a minute's thought"
    after = _tip(link, cal)
    assert np.linalg.norm(after - before - [5.0, 0.0, 0.0]) < 0.5
    c.key("f")
    assert c.finish() == "parked"
    assert np.linalg.norm(_tip(link, cal) - np.asarray(cal.park)) < 0.5
    assert protocol_sim.entry("slow")["fw"].wd_ms == 5000  # the watchdog is back for painting
    protocol_sim.entry("slow")["fw"].skew += 60.0
    link.ser.read(0)
    assert protocol_sim.entry("slow")["fw"].held  # and it fires again
    link.ser.close()
    protocol_sim.forget("slow")


def test_calibrate_cli_ctrl_c_parks_and_exits_130(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from typer.testing import CliRunner

    from brushbot.cli import robot_calibrate, robot_cmd

    monkeypatch.setenv("BRUSHBOT_CONFIG_DIR", str(tmp_path))
    protocol_sim.register("cc", World(), reset_on_open=False)
    keys = iter("ffff")

    def key() -> str:
        k = next(keys, None)
        if k is None:
            raise KeyboardInterrupt
        return k

    monkeypatch.setattr(robot_calibrate, "_read_key", key)
    r = CliRunner().invoke(robot_cmd.robot_app, ["calibrate", "--port", "sim://cc"])
    assert r.exit_code == 130, r.output
    assert "parked" in r.output and "not saved" in r.output
    assert not calib.default_path().exists()
    link = connect("sim://cc")
    assert np.linalg.norm(_tip(link, calib.Calibration()) - np.asarray(calib.Calibration().park)) < 0.5
    link.ser.close()
    protocol_sim.forget("cc")


def test_settings_are_editable_in_the_calibrator() -> None:
    protocol_sim.register("edit", World())
    link = connect("sim://edit")
    c = Calibrator(calib.Calibration(), link)
    assert c.edit("brush_mm 8") == "brush_mm = 8" and c.cal.brush_mm == 8.0
    assert c.edit("tool_mm 162.5") == "tool_mm = 162.5" and c.cal.arm.tool_mm == 162.5
    assert "between" in c.edit("press_mm 40") and c.cal.press_mm == 1.0
    assert c.edit("colour red").startswith("set one of")
    link.ser.close()
    protocol_sim.forget("edit")
