"""A reward's exact gain of painting strokes over the pixels they cover, where its per-pixel error
has no closed form (L2's, from a few sums per stroke, is in ``planners/greedy/exact.py``).

Both functions take the pixels a group of picks reads: canvas ``o`` and target ``y`` ``(3, k, n)``,
weight ``wt`` ``(k, n)``, each of a pick's ``m`` strokes' coverage ``alpha`` ``(k, m, n)`` and colour
``colour`` ``(k, m, 3)``, and return Σ w·(err(o) − err(o + α(c − o))) ``(k, m)``.
"""

from __future__ import annotations

from collections.abc import Callable

import torch

PixelError = Callable[[torch.Tensor, torch.Tensor], torch.Tensor]


def painted_gains(error: PixelError, o: torch.Tensor, y: torch.Tensor, wt: torch.Tensor, alpha: torch.Tensor,
                  colour: torch.Tensor) -> torch.Tensor:
    """Any per-pixel ``error``: every stroke painted on its pixels as a new patch ``(3, k, m, n)``."""
    painted = o[:, :, None] + alpha[None] * (colour.permute(2, 0, 1)[..., None] - o[:, :, None])
    after = error(painted, y[:, :, None]).sum(0)  # (k, m, n)
    before = (error(o, y).sum(0) * wt).sum(-1, keepdim=True)  # (k, 1)
    return before - torch.bmm(after, wt[..., None])[..., 0]


def clipped_l1_gains(clip: float, o: torch.Tensor, y: torch.Tensor, wt: torch.Tensor, alpha: torch.Tensor,
                     colour: torch.Tensor) -> torch.Tensor:
    """The clipped L1 min(|c − y|, ``clip``): the painted error of a channel is ``e + α(c − o)``
    (e = o − y), made, clipped and summed in place one channel at a time, and weighted over the
    pixels by one matrix product: 4.6× faster than painting the three channels as new canvases
    (400 picks × 12 strokes × 900 pixels: 34 against 158 ms; a 512-px paint's tiles, cm-l1:
    1.3-1.45 s against 1.7-1.9 s; measured)."""
    e = o - y
    total = None
    for ch in range(3):
        step = colour[..., ch:ch + 1] - o[ch, :, None]  # (k, m, n)
        err = torch.addcmul(e[ch, :, None], alpha, step, out=step).abs_().clamp_(max=clip)
        total = err if total is None else total.add_(err)
    before = (e.abs().clamp_(max=clip).sum(0) * wt).sum(-1, keepdim=True)  # (k, 1)
    return before - torch.bmm(total, wt[..., None])[..., 0]
