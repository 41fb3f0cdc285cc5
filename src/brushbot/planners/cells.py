"""The grid of cells the actor places strokes on: cell centres, and picking a bundle's cells so
that they spread out (shared by the placements)."""

from __future__ import annotations

import torch

from brushbot.render.cache import cached_tensors

#: The actor places strokes on a grid of this many cells per side (4 px cells at 64²).
GRID = 16


@cached_tensors(maxsize=8)
def neighbour_table(grid: int, suppress: int, device: str) -> torch.Tensor:
    """``(g², g²)`` booleans: row i marks the cells within ``suppress`` of cell i (itself too)."""
    yy, xx = torch.meshgrid(torch.arange(grid), torch.arange(grid), indexing="ij")
    y, x = yy.flatten(), xx.flatten()
    near = ((y[:, None] - y[None, :]).abs() <= suppress) & ((x[:, None] - x[None, :]).abs() <= suppress)
    return near.to(device)


@cached_tensors(maxsize=8)
def cell_centres(grid: int, device: str) -> torch.Tensor:
    """``(g², 2)`` (x, y) centre of each grid cell in canvas units."""
    cy, cx = torch.meshgrid(torch.arange(grid), torch.arange(grid), indexing="ij")
    return ((torch.stack([cx, cy], -1).reshape(-1, 2).double() + 0.5) / grid).float().to(device)


def spread_top_k(score: torch.Tensor, k: int, grid: int, suppress: int) -> torch.Tensor:
    """The ``k`` best cells of ``score`` ``(B, g²)``, each pick suppressing its neighbours within
    ``suppress`` cells: ``(B, k)`` flat cell indices, best first."""
    near = neighbour_table(grid, suppress, str(score.device))
    picks = []
    for _ in range(k):
        flat = score.argmax(dim=1)
        picks.append(flat)
        score = score.masked_fill(near[flat], -1e9)
    return torch.stack(picks, dim=1)
