"""The gain map: the closed-form gain of every proposal ``(B, BINS, g, g)``, and the local rounds
that refine a bundle's picks.

For every grid cell and every one of :data:`~brushbot.planners.greedy.proposals.bins.BINS` straight strokes
centred there, the map rates how much that stroke would lower the (mask-)weighted L2 loss — what
the search planner finds by scoring hundreds of candidates, here one sparse product. Its per-pixel
features are the observation's closed-form sums blurred to the brush's width (at paint time the
canvas's own, :class:`~brushbot.planners.greedy.proposals.painting.CanvasView`); nothing in it is learned.
A map regressed on exact gains stayed far from them on a CPU budget and, trained with the
policy, wrecked the ranking (16 faces/val, cm-l1, MSE at 200 strokes 0.0120 → 0.0384), so the
map is the prior alone.
"""

from __future__ import annotations

import torch
from torch import nn

from brushbot.planners.cells import cell_centres
from brushbot.planners.greedy.exact import ChosenStrokes
from brushbot.planners.greedy.proposals.bins import ANGLES, BINS, LENGTHS, bin_table
from brushbot.planners.greedy.proposals.closed_form import (
    CLOSED_FORM,
    box_blur,
    closed_form_features,
    closed_form_gain,
    stroke_area_units,
)
from brushbot.planners.greedy.proposals.lines import line_inside, line_mean_matrix
from brushbot.planners.greedy.proposals.local_rounds import (
    EXACT_CANDIDATES,
    best_exact,
    best_nested,
    exact_variant_gains,
    local_variants,
    rate_variants,
    top_variants,
)
from brushbot.planners.greedy.proposals.painting import CanvasView


class GainMap(nn.Module):
    """Observation (or a painting's :class:`CanvasView`) → closed-form gain of every proposal."""

    def __init__(self, grid: int, max_length: float, brush_width: float = 0.05,
                 exact_candidates: int = EXACT_CANDIDATES) -> None:
        super().__init__()
        self.grid, self.max_length, self.brush_width = grid, max_length, brush_width
        #: Variants of each pick the exact round scores on the canvas (``proposals/local_rounds.py``).
        self.exact_candidates = exact_candidates
        length = torch.tensor(LENGTHS).repeat(ANGLES)
        self.register_buffer("area_units", stroke_area_units(length * max_length, brush_width), persistent=False)

    def pixel_features(self, obs: torch.Tensor, view: CanvasView | None = None) -> torch.Tensor:
        """What the map reads along lines, ``(B, CLOSED_FORM, s, s)``: ``view``'s full-resolution
        features, or those of the observation blurred to the brush's width."""
        if view is not None:
            return view.phi
        phi = closed_form_features(obs.contiguous())  # per-pixel arithmetic on channels-last is ~3× slower
        band = box_blur(phi.shape[-1], str(phi.device))  # the box blur as two small matrix products:
        return (band @ phi @ band.t()).contiguous()  # 4–6× faster than pooling (batch 1 and 25)

    def rate(self, phi: torch.Tensor, view: CanvasView | None = None) -> torch.Tensor:
        """The gain map ``(B, BINS, g, g)`` from :meth:`pixel_features` (of ``view``, if given: then
        only the error channel's line means are computed anew)."""
        b, c, size, _ = phi.shape
        g = self.grid
        lines = line_mean_matrix(g, self.max_length, size, str(phi.device))
        units = self.area_units[:, None]
        if view is not None:
            return (self._painting_gain(view, lines, size) * units).permute(2, 1, 0).reshape(b, BINS, g, g)
        # bin = angle · nL + length; the dense side contiguous (the product on a transposed view
        # measured 0.45 against 0.42 ms for 10 channels)
        means = (lines @ phi.reshape(b * c, size * size).t().contiguous()).view(g * g, BINS, b, c)
        inside = line_inside(g, self.max_length, size, str(phi.device))[..., None]  # (g², BINS, 1)
        gain = closed_form_gain(means, inside) * units
        return gain.permute(2, 1, 0).reshape(b, BINS, g, g)

    def _painting_gain(self, view: CanvasView, lines: torch.Tensor, size: int) -> torch.Tensor:
        """:func:`closed_form_gain` per pixel of every line ``(g², BINS, B)`` for a painting's
        features: its error channel's line mean plus the target's part, which the painting keeps
        from stroke to stroke (measured: 0.9 → 0.3 ms a bundle at 64², batch 1)."""
        b = view.error.shape[0]
        static = view.features.static_gains(self.grid, self.max_length)
        error = view.error.reshape(b, size * size)
        # one painting: a matrix-vector product, measured 0.13–0.2 against 0.23–0.33 ms
        error = torch.mv(lines, error[0]) if b == 1 else lines @ error.t().contiguous()
        return error.view(-1, BINS, b).add_(static)

    def _variants(self, phi: torch.Tensor, cells: torch.Tensor, bins: torch.Tensor
                  ) -> tuple[torch.Tensor, torch.Tensor]:
        """The two local rounds of every pick ``(B, k)``: the finer round's variants ``(B, k, n, 4)``
        (middle, turn, length fraction) and their closed-form ratings ``(B, k, n)``."""
        dev = str(phi.device)
        coarse, fine = local_variants(self.grid, dev)
        # the closed-form features and a channel of ones, whose line means are the part on the picture
        phi = torch.cat([phi[:, -CLOSED_FORM:], torch.ones_like(phi[:, :1])], 1)
        pick = torch.cat([cell_centres(self.grid, dev)[cells], bin_table(dev)[bins]], -1)  # (B, k, 4)
        best = best_nested(phi, pick, coarse, self.max_length, self.brush_width)
        return rate_variants(phi, best, fine, self.max_length, self.brush_width)

    @torch.no_grad()
    def refine(self, phi: torch.Tensor, cells: torch.Tensor, bins: torch.Tensor, view: CanvasView | None = None
               ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, ChosenStrokes | None]:
        """The local rounds (``proposals/local_rounds.py``) for every pick ``(B, k)``: its best
        nearby stroke's middle ``(B, k, 2)`` (canvas units), direction ``(B, k, 1)`` (fraction of
        a turn) and length ``(B, k, 1)`` (fraction of the limit). With a ``view`` that asks for
        it, the finer round's :attr:`exact_candidates` best-rated variants are scored exactly on
        its canvas and the best kept (:meth:`exact_best`); then also the chosen strokes with their
        coverage (else None)."""
        var, gain = self._variants(phi, cells, bins)
        chosen = None
        if view is not None and view.exact:
            best, chosen = self.exact_best(top_variants(var, gain, self.exact_candidates), view)
        else:
            best = var.gather(2, gain.argmax(-1)[..., None, None].expand(*gain.shape[:2], 1, 4))[:, :, 0]
        mid, turn, length = best.split((2, 1, 1), -1)
        return mid, turn.remainder(1.0), length, chosen

    @torch.no_grad()
    def refined_gains(self, phi: torch.Tensor, cells: torch.Tensor, bins: torch.Tensor, view: CanvasView
                      ) -> torch.Tensor:
        """What each pick ``(B, k)`` would gain once refined as :meth:`refine` refines it at paint
        time: the exact gain ``(B, k)`` of its best variant on ``view``'s canvas. Too slow to paint
        with for every proposal; ``benchmarks/greedy_headroom.py`` measures what ranking by it gives."""
        var, gain = self._variants(phi, cells, bins)
        top = top_variants(var, gain, self.exact_candidates)
        return exact_variant_gains(top, view, self.max_length, self.brush_width, keep=False)[0].amax(-1)

    def exact_best(self, cand: torch.Tensor, view: CanvasView) -> tuple[torch.Tensor, ChosenStrokes]:
        """The exact round: of each pick's candidates ``(B, k, m, 4)`` the best by its exact gain
        on ``view``'s canvas (:func:`~brushbot.planners.greedy.proposals.local_rounds.best_exact`)."""
        return best_exact(cand, view, self.max_length, self.brush_width)
