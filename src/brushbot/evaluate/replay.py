"""Replaying planned strokes onto canvases fast, for scoring at checkpoints (no gradients).

Same pixels as :func:`brushbot.render.raster.composite` (same coverage patches, same opaque
blend), but the canvas is updated in place: composite copies the whole batch of canvases per
stroke to stay differentiable, which is most of its cost when nothing needs a gradient.
"""

from __future__ import annotations

import torch

from brushbot.core.brush import Brush
from brushbot.render.raster import SEGMENTS, alpha_patches, patch_index, patch_size, to_pixels


@torch.no_grad()
def paint_in_place(canvas: torch.Tensor, ctrl: torch.Tensor, rgb: torch.Tensor, brush: Brush,
                   segments: int = SEGMENTS) -> torch.Tensor:
    """Paint ``ctrl`` ``(B, K, 3, 2)`` / ``rgb`` ``(B, K, 3)`` onto ``canvas`` ``(B, 3, H, W)`` in order;
    returns ``canvas`` (modified)."""
    b, _, h, w = canvas.shape
    k = ctrl.shape[1]
    if k == 0:
        return canvas
    radius = brush.radius * w
    alpha, origin = alpha_patches(to_pixels(ctrl.reshape(b * k, 3, 2), w), radius, patch_size(brush, w),
                                  h, w, segments)
    ph, pw = alpha.shape[-2:]
    idx = patch_index(origin, ph, pw, w).view(b, k, 1, ph * pw).expand(b, k, 3, ph * pw)
    alpha = alpha.view(b, k, 1, ph * pw)
    flat = canvas.view(b, 3, h * w)
    for i in range(k):
        ids = idx[:, i]
        old = flat.gather(2, ids)
        flat.scatter_(2, ids, old + (rgb[:, i, :, None] - old) * alpha[:, i])
    return canvas
