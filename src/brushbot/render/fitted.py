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


def best_colour(alpha: torch.Tensor, old: torch.Tensor, goal: torch.Tensor,
                weight: torch.Tensor | None = None, least_squares: bool = False) -> torch.Tensor:
    """Colour ``(N, 3)`` for flattened patches: alpha ``(N, 1, P)``, old/goal ``(N, 3, P)``.

    By default the coverage-weighted target mean; ``least_squares`` gives the colour that
    minimises the squared error of the soft-edged render, Σ α(y − c(1 − α)) / Σ α² (what a
    planner scoring candidates by L2 wants; it measured 0.0107 vs 0.0120 MSE on the example).
    """
    a = alpha if weight is None else alpha * weight
    if least_squares:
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
    colours = []
    in_place = not (torch.is_grad_enabled() and (ctrl.requires_grad or canvas.requires_grad))
    if in_place:  # nothing to differentiate: one copy of the canvas instead of one per stroke
        flat = flat.clone()
    for i in range(k):
        ids = idx[:, i].expand(b, 3, n)
        a = alpha[:, i]
        old = flat.gather(2, ids)
        goal = goals[:, :, i]
        wt = None if wts is None else wts[:, :, i]
        col = best_colour(a, old, goal, wt)
        colours.append(col)
        new = old + (col[..., None] - old) * a
        flat = flat.scatter_(2, ids, new) if in_place else flat.scatter(2, ids, new)
    return flat.view(b, 3, h, w), torch.stack(colours, dim=1)
