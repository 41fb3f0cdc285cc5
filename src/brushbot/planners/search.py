"""Greedy search planner: each stroke is the best of many candidates for the loss decrease now.

Needs no training. Per stroke: draw candidate start points where the error is largest, give them
random directions, lengths and bends, score them all in one batch (only the pixels each covers,
with the best opaque colour in closed form), then refine the best few by a few rounds of batched
random mutation. The whole batch of canvases (e.g. all tiles) is planned together.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from brushbot.core.brush import Brush
from brushbot.objectives.losses import paint_weight, pixel_error, uses_mask
from brushbot.perception.structure import isophote_angles
from brushbot.planners.base import Plan, Progress, require_pixel_loss
from brushbot.planners.scoring import stroke_gains
from brushbot.render.raster import SEGMENTS, blank


@dataclass
class SearchPlanner:
    loss: str = "l2"
    candidates: int = 192
    """Random candidates per stroke."""
    rounds: int = 3
    """Refinement rounds over the best candidates."""
    keep: int = 4
    """Candidates kept for refinement."""
    children: int = 16
    """Mutations per kept candidate per round."""
    seed: int = 0
    follow_structure: bool = True
    """Aim half the candidates along the target's isophotes (structure tensor)."""
    segments: int = SEGMENTS
    name: str = "search"

    def __post_init__(self) -> None:
        require_pixel_loss("search", self.loss)

    @property
    def reward(self) -> str:
        return self.loss

    @property
    def uses_mask(self) -> bool:
        return uses_mask(self.loss)

    def plan(self, targets: torch.Tensor, strokes: int, brush: Brush, *,
             masks: torch.Tensor | None = None, canvas: torch.Tensor | None = None,
             progress: Progress | None = None, palette: torch.Tensor | None = None) -> Plan:
        """``palette`` ``(K, 3)``: every stroke is chosen and painted with one of these paints."""
        gen = torch.Generator().manual_seed(self.seed)
        b, _, h, w = targets.shape
        canvas = blank(b, h, w) if canvas is None else canvas.clone()
        weight = paint_weight(masks) if masks is not None and uses_mask(self.loss) else None
        ctrls, cols = [], []
        with torch.no_grad():
            flow = isophote_angles(targets).flatten(1) if self.follow_structure else None
            for i in range(strokes):
                ctrl, col = self._one_stroke(canvas, targets, weight, brush, gen, flow, palette)
                canvas = self._paint(canvas, ctrl, col, brush)
                ctrls.append(ctrl)
                cols.append(col)
                if progress:
                    progress(i + 1, strokes)
        if not ctrls:
            return Plan(targets.new_zeros(b, 0, 3, 2), targets.new_zeros(b, 0, 3), canvas)
        return Plan(torch.stack(ctrls, 1), torch.stack(cols, 1), canvas)

    # --- candidates --------------------------------------------------------------------------
    def _random(self, err: torch.Tensor, n: int, brush: Brush, gen: torch.Generator,
                aspect: float, flow: torch.Tensor | None = None) -> torch.Tensor:
        """``(B, n, 3, 2)`` strokes centred where the error map ``(B, H·W)`` is large.

        With ``flow`` (the isophote angle per pixel, ``(B, H·W)``) the first half of the candidates
        run along the image's local structure, as a painter follows a form; the rest point anywhere.
        """
        b, hw = err.shape
        h = round(math.sqrt(hw * aspect)) if aspect != 1 else int(math.isqrt(hw))
        w = hw // h
        prob = err + 1e-8
        pix = torch.multinomial(prob, n, replacement=True, generator=gen)  # (B, n)
        jitter = torch.rand(b, n, 2, generator=gen)
        start = torch.stack([(pix % w).float(), (pix // w).float()], -1)
        start = (start + jitter) / w  # canvas units
        angle = torch.rand(b, n, generator=gen) * (2 * math.pi)
        if flow is not None:
            half = n // 2
            along = flow.gather(1, pix[:, :half]) + 0.3 * torch.randn(b, half, generator=gen)
            angle = torch.cat([along, angle[:, half:]], 1)
        length = brush.max_length * (0.1 + 0.9 * torch.rand(b, n, generator=gen))
        d = torch.stack([angle.cos(), angle.sin()], -1) * length[..., None]
        p0 = start - d / 2
        p2 = start + d / 2
        bend = torch.randn(b, n, 1, generator=gen) * 0.25
        normal = torch.stack([-d[..., 1], d[..., 0]], -1)
        p1 = start + bend * normal
        return self._clip(torch.stack([p0, p1, p2], -2), brush, aspect)

    @staticmethod
    def _clip(ctrl: torch.Tensor, brush: Brush, aspect: float) -> torch.Tensor:
        from brushbot.planners.actions import shorten

        hi = torch.tensor([1.0, aspect])
        ctrl = torch.minimum(torch.maximum(ctrl, torch.zeros(2)), hi)
        return shorten(ctrl, brush.max_length)

    def _mutate(self, ctrl: torch.Tensor, scale: float, brush: Brush, gen: torch.Generator,
                aspect: float) -> torch.Tensor:
        noise = torch.randn(ctrl.shape, generator=gen) * (scale * brush.max_length)
        return self._clip(ctrl + noise, brush, aspect)

    # --- scoring -----------------------------------------------------------------------------
    def _score(self, ctrl: torch.Tensor, canvas: torch.Tensor, target: torch.Tensor,
               weight: torch.Tensor | None, brush: Brush,
               palette: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        return stroke_gains(ctrl, canvas, target, weight, self.loss, brush, self.segments, palette)

    def _one_stroke(self, canvas: torch.Tensor, target: torch.Tensor, weight: torch.Tensor | None,
                    brush: Brush, gen: torch.Generator,
                    flow: torch.Tensor | None = None,
                    palette: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        b, _, h, w = canvas.shape
        aspect = h / w
        err = pixel_error(self.loss, canvas, target).sum(1)
        if weight is not None:
            err = err * weight[:, 0]
        cand = self._random(err.reshape(b, h * w), self.candidates, brush, gen, aspect, flow)
        gain, _ = self._score(cand, canvas, target, weight, brush, palette)
        top = gain.topk(min(self.keep, gain.shape[1]), dim=1)
        best = cand.gather(1, top.indices[..., None, None].expand(-1, -1, 3, 2))
        best_gain = top.values
        scale = 0.08
        for _ in range(self.rounds):
            kids = self._mutate(best.repeat_interleave(self.children, dim=1), scale, brush, gen, aspect)
            pool = torch.cat([best, kids], 1)
            g, _ = self._score(kids, canvas, target, weight, brush, palette)
            allg = torch.cat([best_gain, g], 1)
            top = allg.topk(best.shape[1], dim=1)
            best = pool.gather(1, top.indices[..., None, None].expand(-1, -1, 3, 2))
            best_gain = top.values
            scale *= 0.5
        winner = best[:, :1]
        _, col = self._score(winner, canvas, target, weight, brush, palette)
        return winner[:, 0], col[:, 0]

    @staticmethod
    def _paint(canvas: torch.Tensor, ctrl: torch.Tensor, col: torch.Tensor, brush: Brush) -> torch.Tensor:
        from brushbot.render.raster import composite

        return composite(canvas, ctrl[:, None], col[:, None], brush)
