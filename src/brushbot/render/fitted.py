"""Compositing strokes whose colour is chosen in closed form: the best opaque paint for the
pixels the stroke covers.

The colour is the coverage-weighted mean of the target under the stroke, k = Σ α·y / Σ α. (The
exact least-squares colour Σ α(y − c(1 − α)) / Σ α² over-corrects for the soft anti-aliased edge
and comes out darker or lighter than the paint really needed; a real brush has no soft edge.)
Planners then only have to choose *where* to paint, which is what decides the human-like order.
"""

from __future__ import annotations

import torch

from brushbot.core.brush import Brush
from brushbot.render.raster import SEGMENTS, alpha_patches, patch_index, patch_size, to_pixels
from brushbot.render.straight import is_straight


def best_colour(alpha: torch.Tensor, old: torch.Tensor | None, goal: torch.Tensor,
                weight: torch.Tensor | None = None, least_squares: bool = False) -> torch.Tensor:
    """Colours ``(N, 3[, K])`` for flattened patches: alpha ``(N, 1[, K], P)``, old/goal
    ``(N, 3[, K], P)`` (``old``, the canvas under the stroke, matters only to the least-squares fit).

    By default the coverage-weighted target mean; ``least_squares`` gives the colour that
    minimises the squared error of the soft-edged render, Σ α(y − c(1 − α)) / Σ α² (what a
    planner scoring candidates by L2 wants; it measured 0.0107 vs 0.0120 MSE on the example).
    """
    a = alpha if weight is None else alpha * weight
    if least_squares:
        if old is None:
            raise ValueError("the least-squares colour needs the canvas under the stroke")
        num = (a * (goal - old * (1.0 - alpha))).sum(-1)
        return (num / (a * alpha).sum(-1).clamp_min(1e-6)).clamp(0.0, 1.0)
    return ((a * goal).sum(-1) / a.sum(-1).clamp_min(1e-6)).clamp(0.0, 1.0)


def composite_fitted(
    canvas: torch.Tensor, ctrl: torch.Tensor, target: torch.Tensor, brush: Brush,
    weight: torch.Tensor | None = None, segments: int = SEGMENTS,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Paint ``ctrl`` ``(B, K, 3, 2)`` onto ``canvas`` in order, each with its best colour.

    ``weight`` ``(B, 1, H, W)`` weights the colour fit (a content mask); returns the new canvases
    and the colours used ``(B, K, 3)``. Differentiable with respect to the control points.
    """
    b, _, h, w = canvas.shape
    k = ctrl.shape[1]
    if k == 0:
        return canvas, canvas.new_zeros(b, 0, 3)
    painting = not (torch.is_grad_enabled() and (ctrl.requires_grad or canvas.requires_grad))
    if painting and is_straight(ctrl):  # a straight stroke's polyline is its chord: one segment, the same
        segments = 1  # coverage (with gradients, the middle point's would be lost)
    alpha, origin = alpha_patches(to_pixels(ctrl.reshape(b * k, 3, 2), w), brush.radius * w,
                                  patch_size(brush, w), h, w, segments)
    ph, pw = alpha.shape[-2:]
    n = ph * pw
    idx = patch_index(origin, ph, pw, w).view(b, k, 1, n)
    alpha = alpha.view(b, k, 1, n)
    flat = canvas.reshape(b, 3, h * w)
    # The target under every stroke of the bundle at once; only the canvas changes stroke by stroke.
    goals = target.reshape(b, 3, h * w).gather(2, idx.reshape(b, 1, k * n).expand(b, 3, k * n)).view(b, 3, k, n)
    wts = None if weight is None else weight.reshape(b, 1, h * w).gather(2, idx.reshape(b, 1, k * n)).view(b, 1, k, n)
    # The colour depends on the target and coverage only, so the whole bundle's is fitted at once.
    a_all = alpha.transpose(1, 2)  # (B, 1, K, n)
    colours = best_colour(a_all, None, goals, wts)  # (B, 3, K)
    if painting:
        if k > 1:  # strokes that share no pixel are painted in any order alike: all at once
            painted = _paint_apart(canvas, alpha.view(b, k * n), idx.view(b, k * n), colours, n)
            if painted is not None:
                return painted, colours.transpose(1, 2)
        return _paint_patches(canvas, alpha.view(b * k, 1, ph, pw), origin, colours), colours.transpose(1, 2)
    for i in range(k):
        ids = idx[:, i].expand(b, 3, n)
        a = alpha[:, i]
        old = flat.gather(2, ids)
        col = colours[:, :, i, None]
        flat = flat.scatter(2, ids, old + (col - old) * a)
    return flat.view(b, 3, h, w), colours.transpose(1, 2)


def _paint_apart(canvas: torch.Tensor, alpha: torch.Tensor, idx: torch.Tensor, colours: torch.Tensor,
                 n: int) -> torch.Tensor | None:
    """Paint a bundle at once when no two of its strokes cover the same pixel (a bundle's strokes
    are chosen not to overlap), or None when some do: ``alpha`` and ``idx`` ``(B, K·n)`` (patch
    coverage and flat canvas indices, stroke-major), ``colours`` ``(B, 3, K)``. Each pixel then
    gets at most one stroke's change, so adding the changes is painting them in order — in a
    dozen operations instead of a few per stroke."""
    b, _, h, w = canvas.shape
    hits = (alpha > 0).to(alpha.dtype)
    covered = torch.zeros(b, h * w, dtype=alpha.dtype, device=alpha.device).scatter_add_(1, idx, hits)
    if bool((covered > 1).any()):
        return None
    flat = canvas.reshape(b, 3, h * w).clone()
    where = idx[:, None].expand(b, 3, idx.shape[1])
    old = flat.gather(2, where)
    change = (colours.repeat_interleave(n, dim=2) - old).mul_(alpha[:, None])
    return flat.scatter_add_(2, where, change).view(b, 3, h, w)


def _paint_patches(canvas: torch.Tensor, alpha: torch.Tensor, origin: torch.Tensor,
                   colours: torch.Tensor) -> torch.Tensor:
    """Nothing to differentiate: paint each stroke in place on a copy of the canvas, through a
    view of its patch (a patch is a rectangle of the canvas), one operation per stroke instead of a
    gather, a blend and a scatter. ``alpha`` ``(B·K, 1, ph, pw)``, ``colours`` ``(B, 3, K)``."""
    b, _, k = colours.shape
    ph, pw = alpha.shape[-2:]
    out = canvas.clone()
    cols = colours.transpose(1, 2).reshape(b * k, 3, 1, 1).unbind(0)
    for j, ((ox, oy), col, a) in enumerate(zip(origin.tolist(), cols, alpha.unbind(0), strict=True)):
        out[j // k, :, oy:oy + ph, ox:ox + pw].lerp_(col, a)
    return out
