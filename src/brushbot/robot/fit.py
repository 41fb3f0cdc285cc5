"""Calibration from touched marks: tool length, joint offsets and gains, the sheet, its heights.

The user jogs the brush tip onto marks of known position on the sheet (its corners, its centre,
edge midpoints) until it just touches. Each touch gives the servo angles and the mark's sheet
coordinates; a damped least-squares fit (Levenberg–Marquardt) finds the arm parameters and the
sheet's pose that put the modelled tip on every mark. Three corner touches can only fit where
the sheet is; with ≥ 4 marks spread over the sheet the gains and the tool length show in how the
arm's error changes across it. Priors keep the fit near the nominal arm where the marks cannot
tell parameters apart. What the fit cannot explain along the sheet's normal becomes its height
map (warped paper, a soft pad underneath); the rest is the residual shown to the user.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from brushbot.robot import kinematics
from brushbot.robot.calibration import Calibration, Paper

#: Joints whose offset is fitted (the base's offset defines the robot frame's +x, so it is kept).
OFFSET_JOINTS = ("shoulder", "elbow", "wrist")
GAIN_JOINTS = ("base", "shoulder", "elbow", "wrist")
#: How far the fit may stray from the nominal arm without evidence: the prior's standard
#: deviations, against a touch's ~0.2 mm (tool mm, offsets degrees, gains).
TOUCH_MM = 0.2
PRIOR = {"tool": 100.0, "offset": 30.0, "gain": 0.3, "play": 1.0, "link": 5.0}
#: Link lengths fitted beside the tool (a Braccio's parts are off by millimetres) — only from
#: more equations (3 per touch) than parameters, so fewer marks cannot trade a link for a touch.
LINKS = ("upper_arm_mm", "forearm_mm", "base_height_mm")
N_PARAMS = 19
#: Joints whose play is fitted from the direction each touch approached from (see backlash.py).
PLAY_JOINTS = ("base", "wrist")
MIN_TOUCHES = 4


@dataclass(frozen=True)
class Touch:
    servo: tuple[float, ...]  #: the commanded servo angles when the tip touched the mark
    uv: tuple[float, float]  #: the mark in sheet mm: u from top-left toward top-right, v toward bottom-left
    #: Direction (±1, 0 unknown) the base and the wrist servo last moved in before the touch.
    dirs: tuple[float, float] = (0.0, 0.0)


@dataclass(frozen=True)
class FitResult:
    cal: Calibration
    residual_mm: np.ndarray  #: per touch, distance left between the fitted tip and its mark
    height_mm: np.ndarray  #: per touch, the part of it along the sheet normal (→ height map)
    #: per touch, how far its mark lies from where a fit of the other touches puts it (mm): a
    #: badly touched mark is pulled toward by the fit, so its own residual hides what this shows
    loo_mm: np.ndarray

    def summary(self) -> str:
        inplane = np.sqrt(np.maximum(self.residual_mm**2 - self.height_mm**2, 0.0))
        a, j = self.cal.arm, self.cal.joints
        gains = ", ".join(f"{n} {j[n].gain:.3f}" for n in GAIN_JOINTS)
        play = ", ".join(f"{n} {2 * j[n].backlash_deg:.2f}°" for n in PLAY_JOINTS)
        return (f"fitted from {len(self.residual_mm)} touches: tool {a.tool_mm:.1f} mm, gains {gains}, "
                f"play {play}; "
                f"residual in the sheet's plane max {inplane.max():.2f} mm, height max "
                f"{np.abs(self.height_mm).max():.2f} mm (kept as the sheet's height map)")


def _rot(v: np.ndarray) -> np.ndarray:
    """Rotation matrix of a rotation vector (Rodrigues)."""
    th = float(np.linalg.norm(v))
    if th < 1e-12:
        return np.eye(3)
    k = v / th
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(th) * kx + (1 - np.cos(th)) * kx @ kx


def _kabsch(src: np.ndarray, dst: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation vector and translation that best map ``src`` points onto ``dst``."""
    cs, cd = src.mean(0), dst.mean(0)
    u, _, vt = np.linalg.svd((src - cs).T @ (dst - cd))
    d = np.sign(np.linalg.det(vt.T @ u.T))
    r = vt.T @ np.diag([1, 1, d]) @ u.T
    ang = np.arccos(np.clip((np.trace(r) - 1) / 2, -1, 1))
    if ang < 1e-9:
        return np.zeros(3), cd - cs
    w = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / (2 * np.sin(ang))
    return w * ang, cd - r @ cs


def _arm(cal: Calibration, x: np.ndarray) -> Calibration:
    joints = dict(cal.joints)
    for i, n in enumerate(OFFSET_JOINTS):
        joints[n] = replace(joints[n], offset_deg=float(x[1 + i]))
    for i, n in enumerate(GAIN_JOINTS):
        joints[n] = replace(joints[n], gain=float(x[4 + i]))
    for i, n in enumerate(PLAY_JOINTS):
        joints[n] = replace(joints[n], backlash_deg=float(abs(x[14 + i])))
    links = {n: float(x[16 + i]) for i, n in enumerate(LINKS)}
    return replace(cal, joints=joints, arm=replace(cal.arm, tool_mm=float(x[0]), **links))


def _real_servo(s: np.ndarray, dirs: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Where the servos really are: a joint with play lags its command in the last direction."""
    out = s.copy()
    out[:, 0] -= x[14] * dirs[:, 0]
    out[:, 3] -= x[15] * dirs[:, 1]
    return out


def fit_touches(cal: Calibration, touches: list[Touch], width_mm: float, height_mm: float,
                iterations: int = 60) -> FitResult:
    """The calibration that best explains the touches (raises ValueError with fewer than 4)."""
    if len(touches) < MIN_TOUCHES:
        raise ValueError(f"need at least {MIN_TOUCHES} touched marks to fit, have {len(touches)}")
    s = np.array([t.servo for t in touches], dtype=np.float64)
    dirs = np.array([t.dirs for t in touches], dtype=np.float64)
    uv = np.array([[*t.uv, 0.0] for t in touches], dtype=np.float64)
    x0 = np.array([cal.arm.tool_mm, *(cal.joints[n].offset_deg for n in OFFSET_JOINTS),
                   *(cal.joints[n].gain for n in GAIN_JOINTS)])
    sigma = np.array([PRIOR["tool"], *[PRIOR["offset"]] * 3, *[PRIOR["gain"]] * 4])
    play0 = np.array([cal.joints[n].backlash_deg for n in PLAY_JOINTS])
    links0 = np.array([getattr(cal.arm, n) for n in LINKS])
    link_sigma = PRIOR["link"] if 3 * len(touches) > N_PARAMS else 1e-3  # held at the nominal
    rv, t = _kabsch(uv, kinematics.forward(cal, s))
    x = np.concatenate([x0, rv, t, play0 if dirs.any() else [0.0, 0.0], links0])

    def resid(x: np.ndarray) -> np.ndarray:
        tips = kinematics.forward(_arm(cal, x), _real_servo(s, dirs, x))
        marks = uv @ _rot(x[8:11]).T + x[11:14]
        return np.concatenate([((tips - marks) / TOUCH_MM).ravel(), (x[:8] - x0) / sigma,
                               (x[14:16] - play0) / PRIOR["play"], (x[16:] - links0) / link_sigma])

    r = resid(x)
    lam = 1e-3
    for _ in range(iterations):
        jac = _jacobian(resid, x, len(r))
        g = jac.T @ jac
        step = np.linalg.solve(g + lam * np.diag(np.diag(g) + 1e-12), -jac.T @ r)
        r_new = resid(x + step)
        if r_new @ r_new < r @ r:
            x, r, lam = x + step, r_new, lam / 3
            if np.abs(step).max() < 1e-9:
                break
        else:
            lam *= 4
    arm = _arm(cal, x)
    rot, t = _rot(x[8:11]), x[11:14]
    corner = lambda u, v: tuple(float(c) for c in rot @ [u, v, 0.0] + t)  # noqa: E731
    normal = rot[:, 2] if rot[2, 2] >= 0 else -rot[:, 2]
    d = kinematics.forward(arm, _real_servo(s, dirs, x)) - (uv @ rot.T + t)
    dz = d @ normal
    hmap = tuple((float(u), float(v), float(z)) for (u, v, _), z in zip(uv, dz, strict=True))
    paper = Paper(corner(0, 0), corner(width_mm, 0), corner(0, height_mm), height_map=hmap)
    loo = _leave_one_out(_jacobian(resid, x, len(r)), r, len(touches)) * TOUCH_MM
    return FitResult(replace(arm, paper=paper), np.linalg.norm(d, axis=1), dz, loo)


def _jacobian(resid: Callable[[np.ndarray], np.ndarray], x: np.ndarray, m: int) -> np.ndarray:
    jac = np.empty((m, len(x)))
    for k in range(len(x)):
        h = 1e-6 * max(1.0, abs(x[k]))
        d = np.zeros_like(x)
        d[k] = h
        jac[:, k] = (resid(x + d) - resid(x - d)) / (2 * h)
    return jac


def _leave_one_out(jac: np.ndarray, r: np.ndarray, n: int) -> np.ndarray:
    """Per touch, the size of its residual had the fit not seen it (the linearised deletion
    residual ``(I − H_ii)⁻¹ r_i`` of its three rows; the priors keep ``I − H_ii`` invertible)."""
    cov = np.linalg.inv(jac.T @ jac)
    out = np.empty(n)
    for i in range(n):
        rows = slice(3 * i, 3 * i + 3)
        h = jac[rows] @ cov @ jac[rows].T
        out[i] = float(np.linalg.norm(np.linalg.solve(np.eye(3) - h + 1e-9 * np.eye(3), r[rows])))
    return out
