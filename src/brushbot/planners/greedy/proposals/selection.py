"""Choosing a bundle's strokes from a gain map: the best cell's best bin, greedily, never two
strokes that overlap.

The gains are each stroke's alone; two strokes of one bundle that overlap share pixels, so the
second's gain would be counted twice (measured: bundles of long early strokes piled onto one
spot; ruling overlaps out lowered the MSE after 30 strokes by a quarter, docs/TRAINING.md).
"""

from __future__ import annotations

import numpy as np
import torch

from brushbot.planners.greedy.proposals.bins import BINS, bin_table
from brushbot.render.cache import cached_tensors


def select_proposals(gains: torch.Tensor, k: int, suppress: int = 1, explore: float | torch.Tensor = 0.0,
                     generator: torch.Generator | None = None,
                     max_length: float = 0.5) -> tuple[torch.Tensor, torch.Tensor]:
    """The ``k`` best proposals of a map ``(B, BINS, g, g)``, one per cell (its best bin),
    greedily, each pick ruling out the cells whose best strokes would overlap its own
    (:func:`overlap_table`) or that lie within ``suppress`` cells: flat cells ``(B, k)`` and
    their bins ``(B, k)``.

    Choosing among all bins of a cell rather than its best alone measured the same (8 faces/val)
    at several times the cost.

    ``explore`` > 0 adds Gumbel noise to each cell's best gain, scaled by ``explore`` × the map's
    best (gains shrink as a painting fills in, so a fixed scale would swamp the late ones): the
    trainer's exploration. Painting is greedy (0). A tensor ``(B, 1)`` gives each map its own.
    ``max_length`` (canvas units) is the brush's, which sets the proposals' lengths.
    """
    b, _, g, _ = gains.shape
    best, arg = gains.flatten(2).max(1)  # (B, g²) per cell: its best bin
    score = best
    if isinstance(explore, torch.Tensor) or explore > 0:
        u = torch.rand(score.shape, generator=generator, device=score.device).clamp(1e-9, 1 - 1e-9)
        scale = explore * best.amax(1, keepdim=True).clamp_min(1e-6)
        score = score - scale * torch.log(-torch.log(u))
    clash, rel = (t.numpy() for t in overlap_table(g, suppress, "cpu", max_length))
    # the greedy picks one after another in numpy: a few small operations per pick, each a
    # fraction of a torch operation's fixed cost (measured: 0.2 against 0.7 ms for 20 picks)
    score_np = score.detach().cpu().numpy().copy()
    arg_np = arg.cpu().numpy()
    rows = np.arange(b)
    picks = np.empty((b, k), dtype=np.int64)
    for i in range(k):
        cell = score_np.argmax(1)  # (B,)
        picks[:, i] = cell
        ruled = clash[arg_np[rows, cell][:, None], arg_np, rel[cell]]  # (B, g²): clash with this pick
        score_np[ruled] = -1e9
    cells = torch.from_numpy(picks).to(gains.device)
    return cells, arg.gather(1, cells)


#: Two proposals overlap when their chords come closer than this (canvas units): the brush's
#: width and a third (of 0.04 … 0.13, measured best on 8 faces/val for cm-l1 and l2).
OVERLAP_DISTANCE = 0.065


def _point_segment(p: torch.Tensor, a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    ab = b - a
    t = (((p - a) * ab).sum(-1) / (ab * ab).sum(-1).clamp_min(1e-12)).clamp(0.0, 1.0)
    return (p - (a + t[..., None] * ab)).norm(dim=-1)


def segment_distance(a1: torch.Tensor, b1: torch.Tensor, a2: torch.Tensor, b2: torch.Tensor) -> torch.Tensor:
    """Shortest distance between segments ``a1 b1`` and ``a2 b2`` (``(…, 2)`` each): 0 where they
    cross, else the least of the four end-to-segment distances."""
    d = torch.stack([_point_segment(a1, a2, b2), _point_segment(b1, a2, b2),
                     _point_segment(a2, a1, b1), _point_segment(b2, a1, b1)]).amin(0)

    def side(p: torch.Tensor, q: torch.Tensor, r: torch.Tensor) -> torch.Tensor:
        return (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0])

    cross = (side(a1, b1, a2) * side(a1, b1, b2) < 0) & (side(a2, b2, a1) * side(a2, b2, b1) < 0)
    return torch.where(cross, torch.zeros_like(d), d)


@cached_tensors(maxsize=8)
def overlap_table(grid: int, suppress: int, device: str, max_length: float = 0.5) -> tuple[torch.Tensor, torch.Tensor]:
    """What a pick rules out, by bins and relative cell offsets: ``clash`` ``(BINS, BINS, (2g−1)²)``
    booleans — a proposal of bin j centred (dx, dy) cells from a pick of bin i overlaps it
    (chords closer than :data:`OVERLAP_DISTANCE`) or lies within ``suppress`` cells — and
    ``rel`` ``(g², g²)``, the offset index of cell b seen from cell a.

    Built once per process, at a painting's start: both chords are symmetric about their
    middles, so an offset clashes as its opposite does and only half of them are measured, and
    only the pairs near enough to clash (32² grid: 0.32 → 0.06 s side by side, the same table)."""
    turn, length = bin_table("cpu").unbind(-1)
    theta = turn * (2 * torch.pi)
    half = (length * max_length / 2)[:, None] * torch.stack([theta.cos(), theta.sin()], -1)  # (BINS, 2)
    w = 2 * grid - 1
    steps = torch.arange(-(grid - 1), grid)
    oy, ox = torch.meshgrid(steps, steps, indexing="ij")
    n = (w * w + 1) // 2  # offsets up to the middle (0, 0), in row-major order; the rest mirror them
    offset = (torch.stack([ox, oy], -1).float() / grid).view(w * w, 2)[:n]
    # chords whose middles lie further apart than their half-lengths and the distance cannot
    # come closer than it: only the rest are measured (a tenth of them at a 32² grid)
    reach = half.norm(dim=-1)
    maybe = offset.norm(dim=-1).view(1, 1, n) < (reach.view(BINS, 1, 1) + reach.view(1, BINS, 1) + OVERLAP_DISTANCE)
    i, j, o = maybe.nonzero(as_tuple=True)
    measured = torch.zeros(BINS, BINS, n, dtype=torch.bool)
    measured[i, j, o] = segment_distance(-half[i], half[i], offset[o] - half[j], offset[o] + half[j]) < OVERLAP_DISTANCE
    measured |= ((ox.abs() <= suppress) & (oy.abs() <= suppress)).view(w * w)[:n]  # (BINS, BINS, n)
    clash = torch.cat([measured, measured[..., :-1].flip(-1)], -1)  # offset w² − 1 − i is offset i's opposite
    cy, cx = torch.meshgrid(torch.arange(grid), torch.arange(grid), indexing="ij")
    cy, cx = cy.flatten(), cx.flatten()
    rel = (cy[None, :] - cy[:, None] + grid - 1) * w + (cx[None, :] - cx[:, None] + grid - 1)
    return clash.contiguous().to(device), rel.to(device)

