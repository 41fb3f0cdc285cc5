"""Teaching a proposed actor's map (agent/proposals.py) what its strokes are worth.

For states from the replay buffer, a sample of (cell, bin) proposals is scored exactly — each
stroke painted alone on the canvas with its best colour, by the search planner's scorer — and the
map's prediction there is regressed on the gain. Half the sample is uniform over the map, half
the proposals the map currently rates highest: an over-rated proposal is the costly error (it
gets painted), so those are checked every update.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

from brushbot.agent.actions import decode
from brushbot.agent.proposals import BINS, proposal_actions
from brushbot.core.brush import Brush
from brushbot.planners.scoring import stroke_gains

#: Map units: loss decrease per pixel and channel, × 1000 (on a blank 64² canvas, cm-l1 gains of
#: random proposals measured up to 2.5 units, 1 at the 90th percentile).
GAIN_UNITS = 1000.0


def gain_targets(cells: torch.Tensor, bins: torch.Tensor, canvas: torch.Tensor, target: torch.Tensor,
                 weight: torch.Tensor | None, loss: str, brush: Brush, grid: int) -> torch.Tensor:
    """Exact gain, in map units, of proposals ``(B, n)`` (flat cells, bins) on these canvases."""
    ctrl = decode(proposal_actions(cells, bins, grid, brush.max_length), brush)
    gain, _ = stroke_gains(ctrl, canvas, target, weight, loss, brush)
    return gain * (GAIN_UNITS / (3 * canvas.shape[-1] * canvas.shape[-2]))


def proposal_loss(pred: torch.Tensor, canvas: torch.Tensor, target: torch.Tensor, weight: torch.Tensor | None,
                  loss: str, brush: Brush, samples: int, generator: torch.Generator) -> torch.Tensor:
    """Huber loss of the map ``pred`` ``(B, BINS, g, g)`` against exact gains at ``samples``
    proposals per state (half uniform, half the map's top-rated)."""
    b, _, g, _ = pred.shape
    flat = pred.permute(0, 2, 3, 1).reshape(b, g * g * BINS)  # index = cell · BINS + bin
    uniform = torch.randint(g * g * BINS, (b, samples - samples // 2), generator=generator, device=pred.device)
    top = flat.detach().topk(samples // 2, dim=1).indices
    idx = torch.cat([uniform, top], 1)
    goal = gain_targets(idx // BINS, idx % BINS, canvas, target, weight, loss, brush, g)
    return F.smooth_l1_loss(flat.gather(1, idx), goal)
