"""Learned placement: the refined placement with its picks chosen by a trained ranker.

Everything but the choice of cells and bins is the refined placement's (``refined.py``): the
closed-form map rates the strokes, the local rounds and the exact round place each pick. The
ranker (``agent/proposals/ranker.py``) reads the observation and the map and scores each cell ×
bin by how likely the search planner is to paint there next; a bundle takes the best-scored
strokes, never two that overlap. With an untrained ranker it paints exactly as the greedy planner.
"""

from __future__ import annotations

import torch

from brushbot.agent.placement.refined import RefinedPlacement
from brushbot.agent.proposals.ranker import Ranker


class LearnedPlacement(RefinedPlacement):
    """Refined placement whose picks a :class:`Ranker` of observations of ``in_ch`` channels chooses."""

    name = "learned"

    def __init__(self, grid: int, max_length: float, in_ch: int, brush_width: float = 0.05) -> None:
        super().__init__(grid, max_length, brush_width)
        self.ranker = Ranker(in_ch)

    def reads_observation(self, view) -> bool:
        return True

    def rank(self, obs: torch.Tensor, gains: torch.Tensor) -> torch.Tensor:
        """The ranker's probabilities over every cell × bin (positive, as the selection wants)."""
        logits = self.ranker(obs, gains)
        return logits.flatten(1).softmax(1).view_as(logits)
