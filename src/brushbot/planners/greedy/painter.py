"""The greedy painter: the refined placement's strokes as they are, with no network at all.

Every stroke is the closed-form gain map's best proposal, moved to its best neighbour by the
local rounds and, at paint time, chosen among its best-rated variants by their exact gains on
the canvas (``planners/greedy/refined.py``). Nothing in it is learned: it is what a refined
policy paints with a neutral head on the same grid, and what ``brushbot paint`` paints by default.
"""

from __future__ import annotations

import torch
from torch import nn

from brushbot.agent.observation import EnvSpec
from brushbot.core.brush import Brush
from brushbot.planners.greedy.exact import ChosenStrokes
from brushbot.planners.greedy.refined import RefinedPlacement
from brushbot.planners.placement import as_placed

#: Cells per side of the greedy planner's gain map. Denser than the policies' 16² (whose networks
#: read one vector per cell): its proposals then lie nearer the strokes the local rounds would
#: find. Measured (all 1,000 faces/val, 200 strokes at 128², MSE@200 ÷ 16²): cm-l1 0.880, l2
#: 0.875, at 1.1 × the time; pilots (16 faces/train): 24² 0.918, 48² 0.879 at 1.6 × the time.
GREEDY_GRID = 32


class GreedyPainter(nn.Module):
    """Paints bundles of ``strokes`` (the size the horizon's schedule is counted in) with ``brush``
    from a gain map of ``grid``² cells, its picks made by ``placement``."""

    def __init__(self, strokes: int = 5, brush: Brush | None = None, grid: int = GREEDY_GRID,
                 placement: type[RefinedPlacement] = RefinedPlacement) -> None:
        super().__init__()
        brush = brush or Brush()
        self.strokes, self.max_length = strokes, brush.max_length
        self.placement = placement(grid, brush.max_length, brush.width)

    def reads_observation(self, view) -> bool:
        return self.placement.reads_observation(view)

    def act(self, obs: torch.Tensor, view=None, *, generator: torch.Generator | None = None,
            sharpness: float | torch.Tensor | None = None, explore: float | torch.Tensor = 0.0,
            strokes: int | None = None) -> tuple[torch.Tensor, torch.Tensor, ChosenStrokes | None]:
        """As :meth:`~brushbot.agent.actor.Actor.act` with a neutral head."""
        k = self.strokes if strokes is None else strokes
        return as_placed(self.placement, obs, k, view, generator=generator, sharpness=sharpness, explore=explore)


def greedy_spec(brush: Brush, use_mask: bool) -> EnvSpec:
    """The greedy painter's schedule: bundles of 5 over a horizon of 40 (200 strokes), 64²
    observations, as the refined policies it paints like."""
    return EnvSpec(brush, 5, 40, 64, use_mask)
