"""Greedy planner: each bundle is the closed-form gain map's best strokes, refined by local
rounds and an exact score on the canvas, with no network and no training
(``planners/greedy/painter.py``). What ``brushbot paint`` paints with by default (reward cm-l1)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import torch

from brushbot.core.brush import Brush
from brushbot.objectives.losses import scoring_loss, uses_mask
from brushbot.planners.base import Plan, Progress, require_pixel_loss
from brushbot.planners.bundles import BundleSettings, plan_bundles
from brushbot.planners.greedy.block_in import BlockIn
from brushbot.planners.greedy.painter import GREEDY_GRID, GreedyPainter, greedy_spec
from brushbot.planners.greedy.refined import RefinedPlacement


@dataclass
class GreedyPlanner:
    reward: str = "cm-l1"
    """The paper's pixel loss it paints for: a cm- loss weights every score by the content mask;
    the exact round ranks strokes by ``objectives/losses.SCORING_LOSS`` of it."""
    settings: BundleSettings = field(default_factory=BundleSettings)
    name: str = "greedy"
    grid: int = GREEDY_GRID
    """Cells per side of its gain map (``planners/greedy/painter.py``); a policy's refined placement is 16²."""
    blocking: BlockIn = field(default_factory=BlockIn)
    """How the first strokes on white paper are laid (``planners/greedy/block_in.py``)."""
    placement: type[RefinedPlacement] = RefinedPlacement
    """How each bundle's strokes are picked and refined, built for the grid and brush: a subclass
    changes one step of it (``benchmarks/greedy_headroom.py`` measures such variants)."""

    def __post_init__(self) -> None:
        require_pixel_loss("greedy", self.reward)

    @property
    def uses_mask(self) -> bool:
        return uses_mask(scoring_loss(self.reward))

    def plan(self, targets: torch.Tensor, strokes: int, brush: Brush, *,
             masks: torch.Tensor | None = None, canvas: torch.Tensor | None = None,
             progress: Progress | None = None, palette: torch.Tensor | None = None) -> Plan:
        """With ``palette`` every stroke is painted, as it is planned, in one of its paints. On white
        paper (no ``canvas``) the first strokes are blocked in (:attr:`blocking`), then bundles."""
        spec = greedy_spec(brush, self.uses_mask)
        painter = GreedyPainter(spec.strokes_per_step, brush, self.grid, self.placement)
        first = None
        n = self.blocking.count(strokes) if canvas is None and self.uses_mask else 0
        if n > 0:
            if masks is None:
                from brushbot.perception.content_mask import content_masks

                masks = content_masks(targets)
            total, inner = strokes, progress
            given = self.settings.middle_bundle  # the user's own wins
            early = replace(self.settings, mask_floor=self.blocking.mask_floor,
                            middle_bundle=self.blocking.middle_bundle if given is None else given)
            first = plan_bundles(painter, spec, self.reward, early, targets, n, masks=self.blocking.weights(masks),
                                 palette=palette, progress=None if inner is None else (lambda i, _k: inner(i, total)))
            canvas = first.canvas
            done = first.ctrl.shape[1]
            progress = None if inner is None else (lambda i, _k: inner(done + i, total))
            strokes -= done
        rest = plan_bundles(painter, spec, self.reward, self.settings, targets, strokes, masks=masks, canvas=canvas,
                            progress=progress, palette=palette)
        if first is None:
            return rest
        return Plan(torch.cat([first.ctrl, rest.ctrl], 1), torch.cat([first.rgb, rest.rgb], 1), rest.canvas)
