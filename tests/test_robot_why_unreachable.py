"""A refused jog says why: too far, too close, or which joint would pass its limit."""

from __future__ import annotations

import numpy as np

from brushbot.robot import calibration as calib
from brushbot.robot.calibration_run import Calibrator
from brushbot.robot.job import connect
from brushbot.robot.sim import protocol_sim
from brushbot.robot.sim.world import World
from brushbot.robot.why_unreachable import why_unreachable


def test_reasons_name_the_cause() -> None:
    cal = calib.Calibration()
    assert why_unreachable(cal, np.array([200.0, 0.0, 20.0])) == ""
    assert why_unreachable(cal, np.array([330.0, 0.0, 120.0])).startswith("too far")
    assert "wrist servo would need" in why_unreachable(cal, np.array([100.0, 0.0, 20.0]))
    assert "elbow servo would need" in why_unreachable(cal, np.array([20.0, 0.0, 0.0]))


def test_jogging_outward_high_up_says_why_it_stops() -> None:
    protocol_sim.register("reach", World())
    link = connect("sim://reach")
    c = Calibrator(calib.Calibration(), link)
    c.step_i = 4
    msgs = [c.key("w") for _ in range(10)]
    refused = [m for m in msgs if m.startswith("unreachable")]
    assert refused and "too far" in refused[0], refused
    link.ser.close()
    protocol_sim.forget("reach")
