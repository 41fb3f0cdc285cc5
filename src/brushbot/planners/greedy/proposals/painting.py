"""A painting's full-resolution features, as the gain map reads them at paint time.

Features of the 64² observation miss what varies within its pixels — late in a painting the
texture a flat stroke cannot match — and rated such strokes too well (measured: 8 faces/val, MSE
at 200 strokes 0.00323 → 0.00291 for cm-l1). So at paint time the closed-form sums are computed
at the canvas's pixels, then averaged down to the observation's size and blurred to the brush's
width as the map's own are. Only the error channel changes as a painting goes on: the target's
channels (and their part of every line's gain) are computed once per painting.

:class:`TargetFeatures` is made once per painting; :meth:`TargetFeatures.at` returns a
:class:`CanvasView` of the canvas now, which the rollout hands to the actor with each bundle.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F

from brushbot.planners.greedy.proposals.bins import BINS
from brushbot.planners.greedy.proposals.closed_form import CLOSED_FORM, box_blur, closed_form_gain, target_sums
from brushbot.planners.greedy.proposals.lines import line_inside, line_mean_matrix
from brushbot.render.resample import downsample


class TargetFeatures:
    """What stays the same while a batch of paintings ``target`` ``(B, 3, H, W)`` is painted: the
    target-only closed-form sums at ``size``², with ``weight`` ``(B, 1, H, W)`` (None: 1), and the
    per-pixel loss ``score_loss`` the exact round ranks strokes by
    (:func:`~brushbot.objectives.losses.scoring_loss` of the reward); ``palette`` ``(K, 3)``: the
    paints every stroke the exact round picks is scored and painted in (None: its fitted colour)."""

    def __init__(self, target: torch.Tensor, weight: torch.Tensor | None, size: int, score_loss: str,
                 palette: torch.Tensor | None = None) -> None:
        self.target, self.size, self.score_loss = target, size, score_loss
        self.palette = None if palette is None else palette.to(target.dtype)
        self.weight = torch.ones_like(target[:, :1]) if weight is None else weight.to(target.dtype)
        self.band = box_blur(size, str(target.device))
        self.static = self.blur(target_sums(target, self.weight))
        self._line_gains: dict[tuple, torch.Tensor] = {}  # memo of :meth:`static_gains`

    def blur(self, x: torch.Tensor) -> torch.Tensor:
        """``x`` at full resolution averaged down to ``size``² and box-blurred to the brush's width."""
        return self.band @ downsample(x, self.size) @ self.band.t()

    def static_gains(self, grid: int, max_length: float) -> torch.Tensor:
        """The target's part of every map line's closed-form gain ``(g², BINS, B)`` (all but the
        error channel's), computed on first use and kept for the painting."""
        key = (grid, max_length)
        if key not in self._line_gains:
            b, size, dev = self.target.shape[0], self.size, str(self.target.device)
            lines = line_mean_matrix(grid, max_length, size, dev)
            target = self.static.reshape(b * (CLOSED_FORM - 1), size * size).t().contiguous()
            means = (lines @ target).view(-1, BINS, b, CLOSED_FORM - 1)
            inside = line_inside(grid, max_length, size, dev)[..., None]
            self._line_gains[key] = closed_form_gain(F.pad(means, (1, 0)), inside)
        return self._line_gains[key]

    def at(self, canvas: torch.Tensor, exact: bool) -> CanvasView:
        """The features of the canvases ``(B, 3, H, W)`` now; ``exact``: whether the fine round
        scores its best variants exactly on them (``planners/greedy/exact.py``)."""
        e2 = (canvas - self.target).pow(2).sum(1, keepdim=True).mul_(self.weight)
        error = self.blur(e2)
        return CanvasView(self, canvas, error, torch.cat([error, self.static], 1), exact)


@dataclass(frozen=True)
class CanvasView:
    """One moment of a painting as the gain map reads it: its canvas, the blurred weighted squared
    error ``(B, 1, s, s)``, all closed-form features ``phi`` ``(B, CLOSED_FORM, s, s)``, and
    whether to score exactly."""

    features: TargetFeatures
    canvas: torch.Tensor
    error: torch.Tensor
    phi: torch.Tensor
    exact: bool
