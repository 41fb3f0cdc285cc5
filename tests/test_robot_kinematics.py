"""IK → FK round trip over the whole sheet, with calibration offsets and signs."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from brushbot.core.brush import Canvas
from brushbot.robot import kinematics
from brushbot.robot.calibration import Calibration, JointCal, from_dict
from brushbot.robot.placement import place


@st.composite
def calibrations(draw: st.DrawFn) -> Calibration:
    joints = {name: JointCal(draw(st.floats(-4, 4)), draw(st.sampled_from([-1, 1])))
              for name in ("base", "shoulder", "elbow", "wrist")}
    joints["base"] = JointCal(joints["base"].offset_deg, 1)  # the base sign only mirrors the sheet
    return Calibration(joints=joints)


@settings(max_examples=60, deadline=None)
@given(cal=calibrations(), u=st.floats(0, 1), v=st.floats(0, 1), lift=st.floats(-1.0, 20.0))
def test_ik_fk_round_trip_over_the_sheet(cal: Calibration, u: float, v: float, lift: float) -> None:
    pl = place(cal, Canvas(200.0, 1.0))
    p = pl.to_robot(np.array([u * 200.0, v * 200.0])) + [0, 0, lift]
    ik = kinematics.inverse(cal, p[None, :])
    if cal.joints["shoulder"].sign == cal.joints["elbow"].sign == cal.joints["wrist"].sign == -1:
        assert ik.ok[0], "the default joint directions must reach the whole sheet"
    if ik.ok[0]:
        quantised = np.round(ik.servo, 2)  # what the protocol carries
        back = kinematics.forward(cal, quantised)[0]
        assert np.linalg.norm(back - p) <= 0.5
        assert abs(ik.tilt[0]) <= cal.max_tilt_deg + 1e-6


def test_whole_default_sheet_reachable_and_near_vertical_in_the_middle() -> None:
    cal = Calibration()
    pl = place(cal, Canvas(200.0, 1.0))
    g = np.stack(np.meshgrid(np.linspace(0, 200, 41), np.linspace(0, 200, 41)), -1).reshape(-1, 2)
    pts = pl.to_robot(g)
    ik = kinematics.inverse(cal, pts)
    assert ik.ok.all()
    err = np.linalg.norm(kinematics.forward(cal, np.round(ik.servo, 2)) - pts, axis=1)
    assert err.max() <= 0.5
    mid = kinematics.inverse(cal, pl.to_robot(np.array([[100.0, 120.0]])))
    assert abs(mid.tilt[0]) < 15


def test_offsets_and_signs_change_the_servo_angles_not_the_tip() -> None:
    base = Calibration()
    cal = from_dict({**base.to_dict(), "joints": {"elbow": {"offset_deg": 3.0, "sign": -1}}})
    p = np.array([[220.0, 30.0, 0.0]])
    a, b = kinematics.inverse(base, p), kinematics.inverse(cal, p)
    assert abs((b.servo[0, 2] - a.servo[0, 2]) - 3.0) < 1e-6
    assert np.allclose(kinematics.forward(cal, b.servo), p, atol=1e-6)


def test_unreachable_points_are_flagged() -> None:
    ik = kinematics.inverse(Calibration(), np.array([[600.0, 0, 0], [0.0, 0, 0], [220.0, 0, 0]]))
    assert ik.ok.tolist() == [False, False, True]
