"""Braccio inverse and forward kinematics with a near-vertical brush.

Model angles (degrees): base yaw (counter-clockwise from +x), then shoulder, elbow and wrist,
each a forward bend from straight up / from the previous link (0 = arm straight up). The brush is
tilted from vertical only as far as needed to reach a point (``tilt`` > 0: tip farther out than
the wrist), the smallest tilt that keeps every joint at least ``MARGIN_DEG`` inside its limits.
All functions are vectorised over points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from brushbot.robot.calibration import JOINTS, LIMITS, Calibration

#: Keep joints this far inside their servo limits, so rounding never lands outside.
MARGIN_DEG = 0.5
#: Tilt candidates are searched on this grid, then refined by bisection to the boundary.
TILT_STEP_DEG = 1.0


@dataclass
class IKResult:
    """Servo angles ``(P, 6)``, brush tilt ``(P,)`` and which points are reachable ``(P,)``."""

    servo: np.ndarray
    tilt: np.ndarray
    ok: np.ndarray


def forward(cal: Calibration, servo: np.ndarray) -> np.ndarray:
    """Brush-tip positions ``(..., 3)`` in mm for servo angles ``(..., 6)``."""
    return forward_model(cal, cal.servo_to_model(servo))


def lean(cal: Calibration, q_deg: np.ndarray) -> np.ndarray:
    """Sign of gravity's pull on each model joint ``(..., 4)``: +1 toward larger angles (the links
    beyond a joint reach out ahead of it), 0 for the base, which carries no moment."""
    q = np.radians(np.asarray(q_deg, dtype=np.float64))
    a = cal.arm
    phi1 = np.pi / 2 - q[..., 1]
    phi2 = phi1 - q[..., 2]
    phi3 = phi2 - q[..., 3]
    wrist = a.tool_mm * np.cos(phi3)
    elbow = a.forearm_mm * np.cos(phi2) + wrist
    shoulder = a.upper_arm_mm * np.cos(phi1) + elbow
    return np.stack([np.zeros_like(wrist), np.sign(shoulder), np.sign(elbow), np.sign(wrist)], axis=-1)


def forward_model(cal: Calibration, q_deg: np.ndarray) -> np.ndarray:
    """Brush-tip positions ``(..., 3)`` for model angles ``(..., 4)`` (degrees)."""
    q = np.radians(np.asarray(q_deg, dtype=np.float64))
    a = cal.arm
    phi1 = np.pi / 2 - q[..., 1]
    phi2 = phi1 - q[..., 2]
    phi3 = phi2 - q[..., 3]
    r = a.upper_arm_mm * np.cos(phi1) + a.forearm_mm * np.cos(phi2) + a.tool_mm * np.cos(phi3)
    z = (a.base_height_mm + a.upper_arm_mm * np.sin(phi1) + a.forearm_mm * np.sin(phi2)
         + a.tool_mm * np.sin(phi3))
    yaw = q[..., 0]
    return np.stack([r * np.cos(yaw), r * np.sin(yaw), z], axis=-1)


def _solve(cal: Calibration, pts: np.ndarray, tilt_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Servo angles for points ``(P, 3)`` at tilts broadcastable to ``(P, K)``; and feasibility."""
    a = cal.arm
    x, y, z = (pts[..., i][..., None] for i in range(3))
    tau = np.radians(tilt_deg)
    r = np.hypot(x, y)
    wr = r - a.tool_mm * np.sin(tau)
    wz = z + a.tool_mm * np.cos(tau) - a.base_height_mm
    d2 = wr * wr + wz * wz
    l1, l2 = a.upper_arm_mm, a.forearm_mm
    c2 = (d2 - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    reach = np.abs(c2) <= 1.0
    q2 = np.arccos(np.clip(c2, -1.0, 1.0))  # elbow bends forward: elbow above the line S–W
    phi1 = np.arctan2(wz, wr) + np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2))
    phi2 = phi1 - q2
    phi3 = -np.pi / 2 + tau
    yaw = np.arctan2(y, x) * np.ones_like(tau)
    q = np.degrees(np.stack([yaw, np.pi / 2 - phi1, q2, phi2 - phi3], axis=-1))
    servo = cal.model_to_servo(q)
    ok = reach.copy()
    for i, name in enumerate(JOINTS[:4]):
        lo, hi = LIMITS[i]
        m = max(MARGIN_DEG, cal.joints[name].backlash_deg)  # room for the backlash overshoot
        ok &= (servo[..., i] >= lo + m) & (servo[..., i] <= hi - m)
    return servo, ok


def inverse(cal: Calibration, points: np.ndarray) -> IKResult:
    """Servo angles for brush-tip points ``(P, 3)`` with the smallest feasible brush tilt."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    n = len(pts)
    m = cal.max_tilt_deg
    grid = np.arange(0.0, m + 1e-9, TILT_STEP_DEG)
    cands = np.concatenate([[0.0], np.stack([grid[1:], -grid[1:]], axis=1).ravel()])  # 0, +1, -1, …
    _, ok = _solve(cal, pts, cands[None, :])
    any_ok = ok.any(axis=1)
    first = np.argmax(ok, axis=1)
    tilt = cands[first]
    # Refine toward zero: bisect between the first feasible tilt and the infeasible one before it.
    lo = np.where(tilt > 0, tilt - TILT_STEP_DEG, np.where(tilt < 0, tilt + TILT_STEP_DEG, 0.0))
    hi = tilt.copy()
    need = any_ok & (tilt != 0)
    for _ in range(20):
        mid = 0.5 * (lo + hi)
        _, okm = _solve(cal, pts, mid[:, None])
        good = okm[:, 0] & need
        hi = np.where(good, mid, hi)
        lo = np.where(need & ~good, mid, lo)
    tilt = np.where(need, hi, tilt)
    servo, ok1 = _solve(cal, pts, tilt[:, None])
    return IKResult(servo=servo[:, 0, :] if n else np.zeros((0, 6)), tilt=tilt, ok=any_ok & ok1[:, 0])


def inverse_at_tilt(cal: Calibration, points: np.ndarray, tilt_deg: float) -> IKResult:
    """Servo angles with the brush at a chosen tilt (calibration touches a mark at several tilts
    so the shoulder's and the elbow's errors can be told apart)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    servo, ok = _solve(cal, pts, np.full((len(pts), 1), float(tilt_deg)))
    return IKResult(servo=servo[:, 0, :], tilt=np.full(len(pts), float(tilt_deg)), ok=ok[:, 0])
