"""Quadratic Bézier geometry shared by every renderer, planner and the robot compiler.

Control points are arrays shaped ``(..., 3, 2)`` (P0, P1, P2; x, y). Everything is vectorised
over the leading dimensions so a whole painting is handled in one call.
"""

from __future__ import annotations

import numpy as np

#: Samples used to measure arc length; a curve at most half the canvas long is then measured to
#: well under 0.1 % of its length.
ARC_SAMPLES = 64


def bezier_points(ctrl: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Points of the curves at parameters ``t`` (shape ``(T,)``) → ``(..., T, 2)``."""
    ctrl = np.asarray(ctrl, dtype=np.float64)
    t = np.asarray(t, dtype=np.float64)[:, None]
    p0, p1, p2 = (ctrl[..., i, None, :] for i in range(3))
    u = 1.0 - t
    return u * u * p0 + 2.0 * u * t * p1 + t * t * p2


def cumulative_length(ctrl: np.ndarray, samples: int = ARC_SAMPLES) -> tuple[np.ndarray, np.ndarray]:
    """Parameters ``t`` and the arc length from P0 up to each, ``(..., samples + 1)``."""
    t = np.linspace(0.0, 1.0, samples + 1)
    pts = bezier_points(ctrl, t)
    seg = np.linalg.norm(np.diff(pts, axis=-2), axis=-1)
    cum = np.concatenate([np.zeros(seg.shape[:-1] + (1,)), np.cumsum(seg, axis=-1)], axis=-1)
    return t, cum


def arc_length(ctrl: np.ndarray, samples: int = ARC_SAMPLES) -> np.ndarray:
    """Length of each curve, ``(...)``."""
    return cumulative_length(ctrl, samples)[1][..., -1]


def split_at(ctrl: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The part of each curve for parameters ``[0, t]``, again a quadratic Bézier (de Casteljau)."""
    ctrl = np.asarray(ctrl, dtype=np.float64)
    t = np.asarray(t, dtype=np.float64)[..., None]
    p0, p1, p2 = ctrl[..., 0, :], ctrl[..., 1, :], ctrl[..., 2, :]
    q1 = p0 + t * (p1 - p0)
    r1 = p1 + t * (p2 - p1)
    end = q1 + t * (r1 - q1)
    return np.stack([p0, q1, end], axis=-2)


def length_limit_parameter(ctrl: np.ndarray, max_length: float) -> np.ndarray:
    """The parameter ``t`` at which each curve reaches ``max_length`` (1 where it is shorter)."""
    t, cum = cumulative_length(ctrl)
    total = cum[..., -1]
    flat_cum = cum.reshape(-1, cum.shape[-1])
    out = np.ones(flat_cum.shape[0])
    for_idx = np.nonzero(flat_cum[:, -1] > max_length)[0]
    for i in for_idx:  # only over-long curves; typically a handful
        out[i] = np.interp(max_length, flat_cum[i], t)
    return out.reshape(total.shape)


def shorten(ctrl: np.ndarray, max_length: float) -> np.ndarray:
    """Cut each over-long curve back to ``max_length`` along its own path.

    The result is still one quadratic Bézier that follows exactly the first part of the original,
    so what is rendered and what the robot paints are the same geometry (the original CML code
    truncated the rendering instead, leaving the executed curve different).
    """
    ctrl = np.asarray(ctrl, dtype=np.float64)
    t = length_limit_parameter(ctrl, max_length)
    out = split_at(ctrl, t)
    keep = t >= 1.0
    out[keep] = ctrl[keep]
    return out
