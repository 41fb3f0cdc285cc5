"""The discrete set of straight strokes a gain map rates at every grid cell: its bins.

A bin is one of :data:`ANGLES` directions over half a turn (a straight stroke centred on a point
and its reverse are the same) times one of :data:`LENGTHS`.
"""

from __future__ import annotations

import torch

from brushbot.render.cache import cached_tensors

#: Directions over half a turn.
ANGLES = 8
#: Stroke lengths as fractions of the brush's limit. The shortest is for the late details, where
#: the search planner's best strokes are a tenth of the canvas long or less.
LENGTHS = (1.0, 0.6, 0.3, 0.15)
BINS = ANGLES * len(LENGTHS)
#: The head is told a proposal's bin as one of this many lengths per direction (the shortest ones
#: share the last), the layout the bundled policies were trained with: it also gets the exact
#: length, so nothing is lost, and the head's input does not depend on LENGTHS.
HEAD_LENGTHS = 3
HEAD_BINS = ANGLES * HEAD_LENGTHS


def head_bins(bins: torch.Tensor) -> torch.Tensor:
    """The head's bin number (of :data:`HEAD_BINS`) of proposal bins."""
    n = len(LENGTHS)
    return torch.div(bins, n, rounding_mode="floor") * HEAD_LENGTHS + (bins % n).clamp(max=HEAD_LENGTHS - 1)


@cached_tensors(maxsize=8)
def bin_table(device: str) -> torch.Tensor:
    """``(BINS, 2)``: each bin's direction (fraction of a full turn) and length fraction."""
    turn = (torch.arange(BINS) // len(LENGTHS)).float() / (2 * ANGLES)
    length = torch.tensor(LENGTHS).repeat(ANGLES)
    return torch.stack([turn, length], -1).to(device)


def bin_turn_length(bins: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Direction (fraction of a full turn) and length fraction ``(..., 1)`` of proposal bins."""
    return bin_table(str(bins.device))[bins].split(1, -1)


def nearest_proposals(ctrl: torch.Tensor, grid: int, max_length: float) -> tuple[torch.Tensor, torch.Tensor]:
    """The map proposal nearest each stroke ``(…, 3, 2)`` (control points, canvas units): the flat
    cell ``(…,)`` of its chord's middle and the bin ``(…,)`` of its chord's direction and length
    (``max_length``: the brush's limit, canvas units)."""
    start, end = ctrl[..., 0, :], ctrl[..., 2, :]
    mid, chord = (start + end) / 2, end - start
    cx, cy = (mid * grid).long().clamp(0, grid - 1).unbind(-1)
    half_turns = torch.atan2(chord[..., 1], chord[..., 0]).remainder(torch.pi) / torch.pi
    angle = (half_turns * ANGLES).round().long() % ANGLES
    lengths = torch.tensor(LENGTHS, dtype=ctrl.dtype, device=ctrl.device)
    length = (chord.norm(dim=-1, keepdim=True) / max_length - lengths).abs().argmin(-1)
    return cy * grid + cx, angle * len(LENGTHS) + length
