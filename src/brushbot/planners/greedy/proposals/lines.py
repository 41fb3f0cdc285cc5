"""Means of per-pixel features along straight lines: what a gain map reads for every stroke.

The gain of an opaque stroke with its best colour is a function of a few sums over its band, so
rating a stroke is reading means of per-pixel features along its line: for the whole map, one
sparse product over every cell, direction and length (:func:`line_mean_matrix`); for a few
strokes anywhere, bilinear samples (:func:`line_means`).
"""

from __future__ import annotations

import warnings

import torch
import torch.nn.functional as F

from brushbot.planners.greedy.proposals.bins import ANGLES, BINS, LENGTHS
from brushbot.render.cache import cached_tensors

#: Samples per line integral of the longest stroke (its length spans this many steps).
LINE_SAMPLES = 16


@cached_tensors(maxsize=8)
def line_points(grid: int, max_length: float, device: str) -> torch.Tensor:
    """Sample points ``(g²·ANGLES·LINE_SAMPLES, 2)`` in [-1, 1] (grid_sample's units): for each cell
    and direction, points along the longest stroke centred there, nearest the centre first."""
    cy, cx = torch.meshgrid(torch.arange(grid), torch.arange(grid), indexing="ij")
    centre = (torch.stack([cx, cy], -1).reshape(-1, 1, 1, 2).double() + 0.5) / grid
    theta = torch.arange(ANGLES).double() * torch.pi / ANGLES
    direction = torch.stack([theta.cos(), theta.sin()], -1).view(1, ANGLES, 1, 2)
    j = torch.arange(LINE_SAMPLES)
    s = ((j // 2).double() + 0.5) * torch.where(j % 2 == 0, 1.0, -1.0) * (max_length / LINE_SAMPLES)
    pts = centre + s.view(1, 1, -1, 1) * direction
    return (pts * 2 - 1).float().reshape(-1, 2).to(device)


@cached_tensors(maxsize=8)
def line_mean_matrix(grid: int, max_length: float, size: int, device: str) -> torch.Tensor:
    """The means along every proposal's line as one sparse matrix ``(g²·BINS, size²)`` (CSR): row
    (cell, bin) holds the bilinear weights — exactly ``grid_sample``'s, zero outside the
    picture — of the nearest ``length_counts()`` samples of :func:`line_points` on a ``size``²
    feature map, over their count. One sparse product then reads all of them at once, twice as
    fast as sampling the points and averaging them (measured at batch 1 and 64).

    The cells lie ``size / grid`` pixels apart, all at the same sub-pixel phase, so every cell's
    rows are one cell's shifted by whole pixels: the weights are computed once, and the rows come
    out in order (a 32² grid's matrix 0.15 → 0.05 s, side by side)."""
    if size % grid:
        raise ValueError(f"a {grid}² grid does not divide a {size}² feature map")
    step = size // grid
    theta = torch.arange(ANGLES, dtype=torch.float64) * torch.pi / ANGLES
    j = torch.arange(LINE_SAMPLES)
    along = ((j // 2).double() + 0.5) * torch.where(j % 2 == 0, 1.0, -1.0) * (max_length / LINE_SAMPLES * size)
    # the first cell's samples in pixel units (pixel k's centre at k): (ANGLES, LINE_SAMPLES, 2)
    pix = (step - 1) / 2 + along.view(1, -1, 1) * torch.stack([theta.cos(), theta.sin()], -1).view(ANGLES, 1, 2)
    base = pix.floor()
    frac = pix - base
    corners = []  # (x, y, weight) of each sample's four pixels
    for dx, dy in ((0, 0), (1, 0), (0, 1), (1, 1)):
        w = (frac[..., 0] if dx else 1 - frac[..., 0]) * (frac[..., 1] if dy else 1 - frac[..., 1])
        corners.append(torch.stack([base[..., 0] + dx, base[..., 1] + dy, w], -1))
    corners = torch.stack(corners, 2)  # (ANGLES, LINE_SAMPLES, 4, 3)
    # each bin's pixels relative to the first cell, shared pixels summed, sorted row-major
    proto = []
    for a in range(ANGLES):
        for n in length_counts():
            x, y, w = corners[a, :n].reshape(-1, 3).unbind(-1)
            keep = w != 0
            key = (y[keep] + size) * (4 * size) + (x[keep] + size)  # offsets are within ±size
            place, slot = torch.unique(key.long(), sorted=True, return_inverse=True)
            proto.append((place, torch.zeros(len(place), dtype=torch.float64).index_add_(0, slot, w[keep] / n)))
    width = max(len(p) for p, _ in proto)
    px = torch.zeros(BINS, width, dtype=torch.long)
    py = torch.zeros(BINS, width, dtype=torch.long)
    pw = torch.zeros(BINS, width, dtype=torch.float64)
    used = torch.zeros(BINS, width, dtype=torch.bool)
    for b, (place, weight) in enumerate(proto):
        px[b, :len(place)] = place % (4 * size) - size
        py[b, :len(place)] = place // (4 * size) - size
        pw[b, :len(place)] = weight
        used[b, :len(place)] = True
    cy, cx = (t.flatten() * step for t in torch.meshgrid(torch.arange(grid), torch.arange(grid), indexing="ij"))
    x = px.unsqueeze(0) + cx.view(-1, 1, 1)  # (g², BINS, width)
    y = py.unsqueeze(0) + cy.view(-1, 1, 1)
    ok = used & (x >= 0) & (x < size) & (y >= 0) & (y < size)
    crow = torch.zeros(grid * grid * BINS + 1, dtype=torch.int32)
    crow[1:] = ok.sum(-1).flatten().cumsum(0).int()
    kept = ok.flatten().nonzero().squeeze(1)  # row-major: rows in order, each row's pixels sorted
    cols = (y * size + x).flatten()[kept].int()
    vals = pw.flatten().float()[kept % (BINS * width)]
    with warnings.catch_warnings():  # "CSR support is in beta": the product we use is tested here
        warnings.simplefilter("ignore", UserWarning)
        # 32-bit indices, as the CPU's sparse kernels take them: a product 1.6–1.8 × faster than
        # with torch's 64-bit ones (one thread, 16² and 32² grids at 64², the same sums)
        return torch.sparse_csr_tensor(crow, cols, vals, (grid * grid * BINS, size * size),
                                       check_invariants=False).to(device)


@cached_tensors(maxsize=8)
def line_inside(grid: int, max_length: float, size: int, device: str) -> torch.Tensor:
    """``(g², BINS)``: the fraction of each proposal's line samples that lie on the picture (its
    :func:`line_mean_matrix` row applied to a picture of ones)."""
    ones = torch.ones(size * size, 1, device=device)
    return (line_mean_matrix(grid, max_length, size, device) @ ones).view(grid * grid, BINS)


def length_counts() -> list[int]:
    """How many of the nearest-first line samples each of :data:`LENGTHS` covers."""
    return [max(2, round(f * LINE_SAMPLES / 2) * 2) for f in LENGTHS]


def line_means(phi: torch.Tensor, centre: torch.Tensor, turn: torch.Tensor, length: torch.Tensor,
               samples: int = LINE_SAMPLES) -> torch.Tensor:
    """Means of features ``phi`` ``(B, C, s, s)`` along straight lines ``(B, n, …)`` given by their
    middle (canvas units), direction (fraction of a turn) and length (canvas units), ``samples``
    evenly spaced points each: ``(B, n, C)``."""
    chord = unit_vectors(turn).mul_(length)  # (B, n, 2): the whole chord
    return sample_lines(phi, centre, chord, _chord_steps(samples, str(phi.device))).mean(-1).transpose(1, 2)


def unit_vectors(turn: torch.Tensor) -> torch.Tensor:
    """Unit vectors ``(…, 2)`` of directions ``(…, 1)`` given as fractions of a turn."""
    theta = turn * (2 * torch.pi)
    return torch.cat([theta.cos(), theta.sin()], -1)


def sample_lines(phi: torch.Tensor, centre: torch.Tensor, step: torch.Tensor, along: torch.Tensor) -> torch.Tensor:
    """Bilinear samples ``(B, C, n, S)`` of ``phi`` at ``centre + along · step`` for lines ``(B, n, 2)``
    and sample positions ``along`` ``(1, 1, S, 1)`` in grid_sample's units (twice canvas units)."""
    b, n = centre.shape[:2]
    # in grid_sample's units (2 · canvas − 1), in one fused step: a painting's time goes to the count
    pts = torch.addcmul((centre * 2 - 1)[:, :, None], along, step[:, :, None])
    vals = F.grid_sample(phi, pts.view(b, n * along.shape[2], 1, 2), align_corners=False)
    return vals.view(b, phi.shape[1], n, along.shape[2])


@cached_tensors(maxsize=8)
def _chord_steps(samples: int, device: str) -> torch.Tensor:
    """``(1, 1, samples, 1)``: where a line's samples lie along its chord, in grid_sample's units
    (twice the fraction of the chord from its middle)."""
    frac = (torch.arange(samples, dtype=torch.float64) + 0.5) / samples - 0.5
    return (2 * frac).float().view(1, 1, -1, 1).to(device)


