"""Why a brush-tip position cannot be reached: the arm too short, the point too close to the
base, or which joint would have to pass its limit — so a refusal can say what to do instead."""

from __future__ import annotations

import numpy as np

from brushbot.robot import kinematics
from brushbot.robot.calibration import JOINTS, LIMITS, Calibration


def why_unreachable(cal: Calibration, point: np.ndarray) -> str:
    """One phrase for a point :func:`kinematics.inverse` refuses (empty when it is reachable)."""
    p = np.asarray(point, dtype=np.float64).reshape(1, 3)
    if kinematics.inverse(cal, p).ok[0]:
        return ""
    m = cal.max_tilt_deg
    tilts = np.concatenate([[0.0], np.arange(1.0, m + 1e-9, 1.0), -np.arange(1.0, m + 1e-9, 1.0)])
    a = cal.arm
    r = float(np.hypot(p[0, 0], p[0, 1]))
    tau = np.radians(tilts)
    wr = r - a.tool_mm * np.sin(tau)
    wz = p[0, 2] + a.tool_mm * np.cos(tau) - a.base_height_mm
    d = np.hypot(wr, wz)
    longest, shortest = a.upper_arm_mm + a.forearm_mm, abs(a.upper_arm_mm - a.forearm_mm)
    if (d > longest).all():
        return (f"too far: the wrist would be {d.min():.0f} mm from the shoulder, the arm reaches "
                f"{longest:.0f} mm (come back toward the base or lower the brush)")
    if (d < shortest).all():
        return "too close to the base: move the brush outward"
    servo, _ = kinematics._solve(cal, p, tilts[None, :])
    lo = np.array([v[0] for v in LIMITS[:4]]) + kinematics.MARGIN_DEG
    hi = np.array([v[1] for v in LIMITS[:4]]) - kinematics.MARGIN_DEG
    s = servo[0, :, :4]
    over = np.maximum(lo - s, 0.0) + np.maximum(s - hi, 0.0)
    over[d > longest] = np.inf
    best = int(np.argmin(over.sum(axis=1)))
    j = int(np.argmax(over[best]))
    return (f"the {JOINTS[j]} servo would need {s[best, j]:.1f}°, outside {lo[j]:g}–{hi[j]:g}° "
            f"(its limits less a {kinematics.MARGIN_DEG:g}° margin), at any brush tilt up to {m:g}°")
