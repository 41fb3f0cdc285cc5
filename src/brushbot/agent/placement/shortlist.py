"""Shortlist placement: a learned ranker shortlists the map's proposals, the exact round decides.

Per bundle, every cell × direction proposal (with the map's best length for that direction) is
scored by the ranker (``agent/ranker.py``); its :data:`SHORTLIST` best are refined as
painting refines a pick (the local rounds, then the exact round on the canvas) and the bundle
takes the best refined ones, never two that overlap. The ranker decides which proposals get
refined at all: a neutral ranker shortlists the map's own best (the ablation).

The first :data:`MAP_UNTIL` of the horizon is painted as the refined placement paints (the map's
picks): there the big shapes are blocked in and the map's choice is as good as the learned one
(64 faces/val, l2: MSE at 30 and 50 strokes equal), at a tenth of the cost.
"""

from __future__ import annotations

import torch

from brushbot.agent.ranker import Ranker
from brushbot.planners.greedy.proposals.bins import ANGLES, BINS, LENGTHS
from brushbot.planners.greedy.proposals.painting import CanvasView
from brushbot.planners.greedy.proposals.selection import select_proposals
from brushbot.planners.greedy.refined import RefinedPlacement
from brushbot.planners.placement import Picks

#: Proposals refined per bundle. Measured (16 faces/val, l2, the map's best N, MSE@200 ÷ greedy):
#: 64 → 0.97, 128 → 0.94, 256 → 0.91 (first 64 faces: ranked by the ranker, 128 → 0.85).
SHORTLIST = 128
#: The fraction of the horizon (the observation's step channel) before which the map picks.
MAP_UNTIL = 0.25
#: Proposals off the shortlist score this plus their map rating: below every listed one, in the
#: map's order, and above the cells selection rules out (-1e9), so a bundle that has used up its
#: shortlist takes the map's next best.
UNLISTED = -1e6
#: The observation channel that holds the step as a fraction of the horizon.
STEP_CHANNEL = 6


def proposal_table(gains: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Every cell × direction proposal of a map ``(B, BINS, g, g)``, direction-major: its bin
    (the map's best length for that direction) and flat cell, both ``(B, ANGLES·g²)``."""
    b, g = gains.shape[0], gains.shape[-1]
    n_len = len(LENGTHS)
    best_len = gains.view(b, ANGLES, n_len, g * g).argmax(2)  # (B, ANGLES, g²)
    bins = (torch.arange(ANGLES, device=gains.device).view(1, ANGLES, 1) * n_len + best_len).reshape(b, -1)
    cells = torch.arange(g * g, device=gains.device).repeat(ANGLES).expand(b, -1)
    return bins, cells


class ShortlistPlacement(RefinedPlacement):
    """The refined placement's rounds over a shortlist the ranker draws from the map."""

    name = "shortlist"

    def __init__(self, grid: int, max_length: float, brush_width: float = 0.05) -> None:
        super().__init__(grid, max_length, brush_width)
        self.ranker = Ranker()

    def reads_observation(self, view: CanvasView | None) -> bool:
        return True  # the ranker reads the canvas

    def pick(self, obs, k, view, *, generator, sharpness, explore, neutral) -> Picks:
        """As the refined placement before :data:`MAP_UNTIL` of the horizon or without a
        canvas to score on; else the shortlist's best. A bundle's paintings are all at one step,
        as :func:`~brushbot.planners.bundles.rollout.rollout` paints them."""
        early = bool((obs[:, STEP_CHANNEL, 0, 0] < MAP_UNTIL).all())
        if early or view is None or not view.exact:
            return super().pick(obs, k, view, generator=generator, sharpness=sharpness, explore=explore,
                                neutral=neutral)
        phi = self.propose.pixel_features(obs, view)
        gains = self.propose.rate(phi, view)
        b, g = gains.shape[0], gains.shape[-1]
        bins, cells = proposal_table(gains)
        with torch.no_grad():
            scores = self.ranker(obs, gains).flatten(1).gather(1, bins * (g * g) + cells)
        short = scores.topk(min(SHORTLIST, scores.shape[1]), 1).indices
        listed_cells, listed_bins = cells.gather(1, short), bins.gather(1, short)
        refined = self.propose.refined_gains(phi, listed_cells, listed_bins, view)
        score = (gains.flatten(1) + UNLISTED).scatter_(1, listed_bins * (g * g) + listed_cells, refined)
        picked_cells, picked_bins = select_proposals(score.view(b, BINS, g, g), k, explore=explore,
                                                     generator=generator, max_length=self.max_length)
        centre, turn, length, chosen = self.propose.refine(phi, picked_cells, picked_bins, view)
        return Picks(picked_cells, centre, [], turn=turn, length=length, chosen=chosen)
