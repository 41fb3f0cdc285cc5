"""Structure placement: strokes start in high-error cells and follow the target's forms.

Each stroke of a bundle is centred near one of the grid cells with the largest remaining error
(weighted by the content mask when the policy sees one), drawn at random ∝ error^sharpness so the
agent does not repaint one spot it cannot fix. The head moves the stroke's middle by up to
±:data:`REACH_CELLS` cells, and its direction number turns the stroke away from the target's
isophote there (0.5 = along it: the way a painter follows a form) instead of naming a direction
outright: policies that named it had collapsed onto near-vertical strokes (94 % of directions
within ±36° of straight up on 16 val faces), which the exact search never paints. The head also
gives the length, bend and shift of each stroke.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F

from brushbot.perception.structure import isophote_angles
from brushbot.planners.cells import GRID, cell_centres, spread_top_k
from brushbot.planners.placement import Picks, Placement

#: A chosen cell suppresses its neighbours within this many cells, so a bundle spreads out.
SUPPRESS = 1
#: How far (in cells) the learned offset can move a stroke's middle from its cell's centre.
REACH_CELLS = 3.0
#: How strongly the cell choice prefers the worst cells, as trained.
TRAINED_SHARPNESS = 2.0
#: Cell-choice sharpness for the second half of the trained horizon, for policies that observe
#: the content mask. Their error map is mask-weighted, and with the trained sharpness the
#: finishing strokes keep crowding the subject; a softer choice there paints the rest too.
#: Measured on the first 200 faces/val images (docs/TRAINING.md): MSE at 200 strokes cm-l2
#: 0.0151 → 0.0139, mask-weighted MSE no worse, the first 100 strokes unchanged; for l1 and l2
#: it is worse (0.0149 → 0.0154, 0.0112 → 0.0117), so they keep theirs.
MASKED_FINISH_SHARPNESS = 1.0


def select_cells(error: torch.Tensor, k: int, grid: int = GRID, suppress: int = SUPPRESS,
                 generator: torch.Generator | None = None,
                 sharpness: float | torch.Tensor = TRAINED_SHARPNESS) -> torch.Tensor:
    """``k`` distinct cells of an error map ``(B, 1, H, W)`` → ``(B, k)`` flat cell indices.

    Cells are drawn with probability ∝ error^sharpness (Gumbel top-k, so distinct), after
    suppressing the neighbours of each pick. Not differentiable (the learned offsets are).
    ``sharpness`` may differ per map: a tensor ``(B, 1, 1)``.
    """
    f = error.shape[-1] // grid
    e = (F.avg_pool2d(error, f) if f * grid == error.shape[-1] else F.adaptive_avg_pool2d(error, grid))[:, 0]
    b = e.shape[0]
    logp = sharpness * torch.log(e.clamp_min(1e-6))
    u = torch.rand(logp.shape, generator=generator, device=e.device).clamp(1e-9, 1 - 1e-9)
    score = logp - torch.log(-torch.log(u))  # Gumbel perturbation
    return spread_top_k(score.reshape(b, -1), k, grid, suppress)


def error_map(obs: torch.Tensor) -> torch.Tensor:
    """Mean absolute error of the observation ``(B, 1, s, s)``, weighted by its mask channel if any."""
    err = (obs[:, 0:3] - obs[:, 3:6]).abs().mean(1, keepdim=True)
    if obs.shape[1] > 9:
        err = err * (0.05 + obs[:, 9:10])  # content mask channel
    return err


def isophote_turns(target: torch.Tensor) -> torch.Tensor:
    """The isophote direction of each pixel of ``target`` ``(B, 3, s, s)`` as a fraction of a full
    turn, flat ``(B, s²)``. A painting's target does not change: computed once per painting."""
    return isophote_angles(target, smooth=3).flatten(1) / (2 * math.pi)


def _turn_at(turns: torch.Tensor, points: torch.Tensor, size: int) -> torch.Tensor:
    """``turns`` ``(B, s²)`` at ``points`` ``(B, k, 2)`` (canvas units) → ``(B, k, 1)``; the nearest
    pixel's, so not differentiable in the points (the network's turn away from it is)."""
    ij = (points * size).long().clamp(0, size - 1)
    return turns.gather(1, ij[..., 1] * size + ij[..., 0])[..., None]


class StructurePlacement(Placement):
    """Error-drawn cells; the head's point is a stroke's middle, its turn relative to the isophote."""

    name = "structure"
    reach_cells = REACH_CELLS

    def __init__(self, max_length: float) -> None:
        super().__init__()
        self.max_length = max_length

    def begin(self, targets, obs_targets, weight, obs_size, score_loss, palette=None):
        """The isophote turns of the observed targets (its view at every bundle)."""
        return isophote_turns(obs_targets)

    def finish_sharpness(self, use_mask: bool) -> float | None:
        return MASKED_FINISH_SHARPNESS if use_mask else None

    def pick(self, obs, k, view, *, generator, sharpness, explore, neutral) -> Picks:
        s = TRAINED_SHARPNESS if sharpness is None else sharpness
        cells = select_cells(error_map(obs), k, generator=generator, sharpness=s)
        turns = isophote_turns(obs[:, 3:6]) if view is None else view
        return Picks(cells, cell_centres(obs.shape[-1] // 4, str(obs.device))[cells], isophotes=turns)

    def place(self, raw, picks, obs):
        g = obs.shape[-1] // 4
        point = (picks.centre + (raw[..., :2] - 0.5) * (2 * self.reach_cells / g)).clamp(0.0, 1.0)
        length = raw[..., 3:4]
        turn = torch.remainder(raw[..., 2:3] - 0.5 + _turn_at(picks.isophotes, point.detach(), obs.shape[-1]), 1.0)
        # the point is the middle of the chord: step back half the stroke's length
        theta = turn * (2 * math.pi)
        half = length * (self.max_length / 2)
        unit = torch.cat([theta.cos(), theta.sin()], -1)
        start = (point - half * unit).clamp(0.0, 1.0)
        return torch.cat([start, turn, length, raw[..., 4:]], -1)
