"""Calibrating on sim://: the user is told where the simulated tip really is against the nearest
sheet mark, and the CLI shows it after every key."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from brushbot.robot import calibration as calib
from brushbot.robot.calibration_run import Calibrator
from brushbot.robot.job import connect
from brushbot.robot.sim import protocol_sim
from brushbot.robot.sim.arm_errors import ArmErrors
from brushbot.robot.sim.tip_view import tip_against_marks
from brushbot.robot.sim.world import World


def _numbers(line: str) -> list[float]:
    return [float(v) for v in re.findall(r"(\d+\.\d) mm", line)]


def test_the_tip_is_shown_against_the_nearest_mark() -> None:
    cal = calib.Calibration()
    protocol_sim.register("tv", World(cal))
    link = connect("sim://tv")
    c = Calibrator(cal, link)
    c.goto(np.array([318.0, 96.0, 3.0]))  # 4 mm along the top edge, 2 mm in, 3 mm up from top-left
    line = tip_against_marks(protocol_sim.entry("tv")["world"])
    assert "above the paper" in line and "right" in line and "down" in line and "top-left corner" in line, line
    assert np.allclose(_numbers(line), [3.0, 4.0, 2.0], atol=0.3), line
    c.finish()
    link.ser.close()
    protocol_sim.forget("tv")


def test_an_arm_unlike_its_calibration_shows_its_real_tip() -> None:
    cal = calib.Calibration()
    protocol_sim.register("tv2", World(cal, errors=ArmErrors(tool_mm=20.0), true_paper=cal.paper))
    link = connect("sim://tv2")
    c = Calibrator(cal, link)
    c.goto(np.array([320.0, 100.0, 3.0]))  # the host thinks: 3 mm over the corner
    line = tip_against_marks(protocol_sim.entry("tv2")["world"])
    height = _numbers(line)[0] * (1 if "above" in line else -1)
    assert abs(height - 3.0) > 5.0, line  # a brush 20 mm longer than calibrated is nowhere near
    c.finish()
    link.ser.close()
    protocol_sim.forget("tv2")


def test_calibrate_cli_shows_the_simulated_tip(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from brushbot.cli import robot_calibrate, robot_cmd

    monkeypatch.setenv("BRUSHBOT_CONFIG_DIR", str(tmp_path))
    protocol_sim.register("tvc", World(), reset_on_open=False)
    monkeypatch.setattr(robot_calibrate, "_read_key", iter("fQ").__next__)
    r = CliRunner().invoke(robot_cmd.robot_app, ["calibrate", "--port", "sim://tvc"])
    assert r.exit_code == 0, r.output
    assert r.output.count("sim: tip") == 2, r.output
    protocol_sim.forget("tvc")
