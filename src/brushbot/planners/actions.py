"""From the actor's numbers in [0, 1] to strokes that a real brush can make.

Six numbers per stroke: the start point (x0, y0), the direction (a fraction of a full turn), the
length (a fraction of the limit), the bend of the middle control point across the chord and its
shift along it. Direction and length are separate so that no direction is longer than another
(with an (dx, dy) box the diagonals are longest, and an early agent learned to paint only those).
Curves that still come out longer than the limit are shortened along their own path (de
Casteljau split), differentiably, so the learner optimises exactly what gets painted.
"""

from __future__ import annotations

import math

import torch

from brushbot.core.brush import Brush
from brushbot.render.cache import cached_tensors
from brushbot.render.raster import curve_samples

STROKE_PARAMS = 6


def _arc_cumulative(ctrl: torch.Tensor, samples: int = 16) -> tuple[torch.Tensor, torch.Tensor]:
    t = torch.linspace(0.0, 1.0, samples + 1, dtype=ctrl.dtype, device=ctrl.device)
    pts = curve_samples(ctrl, samples)
    seg = (pts[..., 1:, :] - pts[..., :-1, :]).norm(dim=-1)
    cum = torch.cat([torch.zeros_like(seg[..., :1]), seg.cumsum(-1)], dim=-1)
    return t, cum


def shorten(ctrl: torch.Tensor, max_length: float) -> torch.Tensor:
    """Torch twin of :func:`brushbot.core.geometry.shorten` for ``(..., 3, 2)`` control points."""
    with torch.no_grad():  # a curve is never longer than its control polygon: most need no arc length
        legs = (ctrl[..., 1:, :] - ctrl[..., :-1, :]).norm(dim=-1).sum(-1)
        if not bool((legs > max_length).any()):
            return ctrl
    t, cum = _arc_cumulative(ctrl)
    with torch.no_grad():
        total = cum[..., -1]
        if not bool((total > max_length).any()):  # nothing to shorten (exact, also for gradients)
            return ctrl
        # parameter where the cumulative length reaches max_length (piecewise-linear inverse)
        j = torch.searchsorted(cum.detach().contiguous(), torch.full_like(total, max_length)[..., None])
        j = j.clamp(1, t.numel() - 1)
        c0 = cum.gather(-1, j - 1)
        c1 = cum.gather(-1, j)
        frac = ((max_length - c0) / (c1 - c0).clamp_min(1e-9)).clamp(0, 1)
        ts = (t[j - 1] + frac * (t[j] - t[j - 1])).squeeze(-1)
        ts = torch.where(total > max_length, ts, torch.ones_like(ts))
    ts = ts[..., None]
    p0, p1, p2 = ctrl[..., 0, :], ctrl[..., 1, :], ctrl[..., 2, :]
    q1 = p0 + ts * (p1 - p0)
    r1 = p1 + ts * (p2 - p1)
    end = q1 + ts * (r1 - q1)
    return torch.stack([p0, q1, end], dim=-2)


@cached_tensors(maxsize=8)
def _quarter_turn(dtype: torch.dtype, device: str) -> torch.Tensor:
    """``(2,)``: (y, x) times this is (x, y) turned a quarter turn."""
    return torch.tensor([-1.0, 1.0], dtype=dtype, device=device)


def chord_on_paper(mid: torch.Tensor, unit: torch.Tensor, half: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """The part on the paper (the unit square) of chords ``mid ± half · unit`` (``(…, 2)``,
    ``(…, 2)``, ``(…, 1)``, ``mid`` on the paper): its start ``(…, 2)`` and length ``(…, 1)``.
    Clamping the start alone would slide a stroke that reaches past the border inwards by what
    is cut off, onto pixels nobody rated."""
    step = unit * half
    flat = step.abs() < 1e-9  # no limit along an axis the chord does not move in
    safe = torch.where(flat, torch.ones_like(step), step)
    a, b = -mid / safe, (1.0 - mid) / safe  # where each coordinate leaves [0, 1], in half-chords
    lo = torch.where(flat, torch.full_like(a, -1.0), torch.minimum(a, b)).amax(-1, keepdim=True).clamp(min=-1.0)
    hi = torch.where(flat, torch.full_like(a, 1.0), torch.maximum(a, b)).amin(-1, keepdim=True).clamp(max=1.0)
    return mid + lo * step, (hi - lo) * half


def decode(action: torch.Tensor, brush: Brush, aspect: float = 1.0) -> torch.Tensor:
    """``(..., 6)`` in [0, 1] → control points ``(..., 3, 2)`` in canvas units, within the limits."""
    square = aspect == 1.0  # the common case: scalar bounds, no bound tensors to build per call
    hi = None if square else torch.tensor([1.0, aspect], dtype=action.dtype, device=action.device)
    p0 = action[..., 0:2] if square else action[..., 0:2] * hi

    def on_paper(x: torch.Tensor) -> torch.Tensor:
        return x.clamp(0.0, 1.0) if square else x.clamp(min=torch.zeros_like(hi), max=hi)

    theta = action[..., 2:3] * (2.0 * math.pi)
    p2 = on_paper(p0 + torch.cat([theta.cos(), theta.sin()], dim=-1) * (action[..., 3:4] * brush.max_length))
    chord = p2 - p0
    normal = chord.flip(-1) * _quarter_turn(action.dtype, str(action.device))
    mid = (p0 + p2) / 2.0 + (action[..., 5:6] - 0.5) * 0.5 * chord + (action[..., 4:5] - 0.5) * normal
    # All three control points on the canvas keep the whole curve on the paper (convex hull).
    mid = on_paper(mid)
    ctrl = torch.stack([p0, mid, p2], dim=-2)
    return shorten(ctrl, brush.max_length)
