"""Exact loss decrease of single candidate strokes, each painted alone with its best colour.

Shared by the search planner (choosing among candidates) and the trainer (improving the actor's
strokes by local search). Only the pixels a stroke covers change the loss, so each candidate is
scored in the smallest of a few patch sizes that holds it.
"""

from __future__ import annotations

import torch

from brushbot.core.brush import Brush
from brushbot.objectives.losses import pixel_error, reward
from brushbot.render.fitted import best_colour
from brushbot.render.raster import SEGMENTS, alpha_patches, patch_index, patch_size, stroke_extent, to_pixels


def patch_buckets(full: int) -> list[int]:
    """Patch sides to score candidates in, smallest first, the last the full stroke patch."""
    return sorted({max(8, round(full * f)) for f in (0.35, 0.5, 0.65, 0.8)} | {full})


def stroke_gains(ctrl: torch.Tensor, canvas: torch.Tensor, target: torch.Tensor, weight: torch.Tensor | None,
                 loss: str, brush: Brush, segments: int = SEGMENTS,
                 palette: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """Loss decrease ``(B, n)`` of each candidate ``ctrl`` ``(B, n, 3, 2)`` painted alone on its
    canvas, and its best colour ``(B, n, 3)`` (least squares for L2 losses, else the coverage mean).
    ``weight`` ``(B, 1, H, W)`` weights the per-pixel loss (a content mask). With ``palette``
    ``(K, 3)`` every candidate is scored with the best paint it can actually have
    (:func:`best_paint`), so a plan is planned in the paints that will be mixed."""
    b, n = ctrl.shape[:2]
    _, _, h, w = canvas.shape
    m = b * n
    px = to_pixels(ctrl.reshape(m, 3, 2), w)
    radius = brush.radius * w
    need = stroke_extent(px, radius, segments)
    owner = torch.arange(b, device=canvas.device).repeat_interleave(n) * (h * w)
    flat_c = canvas.transpose(0, 1).reshape(3, b * h * w)
    flat_y = target.transpose(0, 1).reshape(3, b * h * w)
    flat_w = None if weight is None else weight.reshape(b * h * w)
    gain = canvas.new_empty(m)
    col = canvas.new_empty(m, 3)
    sizes = patch_buckets(patch_size(brush, w))
    lower = 0
    for size in sizes:
        fits = (need > lower) if size == sizes[-1] else (need > lower) & (need <= size)
        sel = fits.nonzero().squeeze(1)
        lower = size
        if len(sel) == 0:
            continue
        alpha, origin = alpha_patches(px[sel], radius, size, h, w, segments)
        ph, pw = alpha.shape[-2:]
        idx = (patch_index(origin, ph, pw, w) + owner[sel, None]).view(-1)
        k = len(sel)
        old = flat_c[:, idx].view(3, k, ph * pw).transpose(0, 1)
        goal = flat_y[:, idx].view(3, k, ph * pw).transpose(0, 1)
        a = alpha.view(k, 1, ph * pw)
        wts = None if flat_w is None else flat_w[idx].view(k, ph * pw)
        if palette is not None:
            gain[sel], col[sel] = best_paint(a, old, goal, wts, loss, palette)
            continue
        c = best_colour(a, old, goal, least_squares=reward(loss).closed_form)
        new = old + (c[..., None] - old) * a
        g = (pixel_error(loss, old, goal) - pixel_error(loss, new, goal)).sum(1)
        if wts is not None:
            g = g * wts
        gain[sel] = g.sum(-1)
        col[sel] = c
    return gain.view(b, n), col.view(b, n, 3)



def best_paint(alpha: torch.Tensor, old: torch.Tensor, goal: torch.Tensor, weight: torch.Tensor | None,
               loss: str, palette: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """The palette paint that lowers the loss most for each flattened patch, and that decrease.

    ``alpha`` ``(N, 1, P)``, ``old``/``goal`` ``(N, 3, P)``, ``weight`` ``(N, P)`` or None,
    ``palette`` ``(K, 3)``. For L2 losses in closed form: painting ``p`` makes the error
    ``e + α·p`` with ``e = old·(1 − α) − goal``, so its loss is ``Σe² + 2 p·Σαe + |p|²·Σα²``
    (weighted sums) — three sums per patch, then K dot products. L1 losses try every paint.
    """
    w = torch.ones_like(alpha[:, 0]) if weight is None else weight  # (N, P)
    w = w[:, None]
    base = (pixel_error(loss, old, goal) * w).sum((1, 2))  # (N,) loss of the patch as it is
    pal = palette.to(old.dtype)
    if reward(loss).closed_form:
        e = old * (1.0 - alpha) - goal
        s_ee = (e * e * w).sum((1, 2))
        s_ae = (alpha * e * w).sum(-1)  # (N, 3)
        s_aa = (alpha * alpha * w).sum(-1)  # (N, 1)
        new_loss = s_ee[:, None] + 2.0 * s_ae @ pal.T + s_aa * (pal * pal).sum(-1)[None]  # (N, K)
    else:
        new_loss = torch.stack([(pixel_error(loss, old + (p[None, :, None] - old) * alpha, goal) * w).sum((1, 2))
                                for p in pal], 1)
    best = new_loss.argmin(1)
    return base - new_loss.gather(1, best[:, None])[:, 0], pal[best]
