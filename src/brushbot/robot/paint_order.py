"""Paint a brush pass in an order with few colour changes and short travel, where occlusion allows.

Strokes are opaque, so swapping two strokes changes the picture only where they overlap in
different colours. Each stroke's footprint (its full width along the curve) is rasterised on a
grid of ``cell_mm`` cells, conservatively (a cell counts if the footprint may touch it). Within each cell
the strokes that cover it, in plan order, form runs of one colour; every run must be painted after
the run before it. Those constraints (linked through one barrier node per run change, so they stay
linear in size) are the only ones: a greedy topological order then keeps the colour on the brush
as long as any stroke of it is free, nearest stroke first, and otherwise switches to the colour
with the most free strokes. The picture is exactly the plan's: counting only part of each width
as covering (so grazing strokes could swap) saved few cleans for a visible change in the picture.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from brushbot.core.geometry import bezier_points


@dataclass(frozen=True)
class OrderConfig:
    cell_mm: float = 1.0  #: occlusion grid (smaller: fewer false overlaps, slower)


def polyline(ctrl_mm: np.ndarray, spacing: float) -> np.ndarray:
    """Points along a quadratic Bézier at most ``spacing`` apart (its control polygon bounds it)."""
    p = np.asarray(ctrl_mm, dtype=np.float64)
    bound = float(np.linalg.norm(p[1] - p[0]) + np.linalg.norm(p[2] - p[1]))
    return bezier_points(p, np.linspace(0.0, 1.0, max(2, int(np.ceil(bound / spacing)) + 1)))


def cells_of(pts: np.ndarray, radius: float, cell: float, shape: tuple[int, int]) -> np.ndarray:
    """Flat indices of the grid cells a disc of ``radius`` swept along ``pts`` may touch."""
    lo = np.floor((pts.min(0) - radius) / cell).astype(int)
    hi = np.ceil((pts.max(0) + radius) / cell).astype(int)
    lo = np.maximum(lo, 0)
    hi = np.minimum(hi, [shape[1], shape[0]])
    if (hi <= lo).any():
        return np.zeros(0, dtype=np.int64)
    gx, gy = np.meshgrid(np.arange(lo[0], hi[0]), np.arange(lo[1], hi[1]))
    centres = (np.stack([gx.ravel(), gy.ravel()], 1) + 0.5) * cell
    d2 = ((centres[:, None, :] - pts[None]) ** 2).sum(-1).min(1)
    near = d2 <= (radius + cell * 0.7072) ** 2  # a cell whose square the disc reaches
    return (gy.ravel()[near] * shape[1] + gx.ravel()[near]).astype(np.int64)


def constraints(ctrl_mm: np.ndarray, widths_mm: np.ndarray, colors: np.ndarray, size_mm: tuple[float, float],
                cfg: OrderConfig) -> tuple[list[list[int]], int]:
    """Successor lists over strokes ``0..N-1`` and barrier nodes ``N..``; returns (succ, nodes)."""
    n = len(ctrl_mm)
    shape = (int(np.ceil(size_mm[1] / cfg.cell_mm)) + 1, int(np.ceil(size_mm[0] / cfg.cell_mm)) + 1)
    cell_ids, owners = [], []
    for i in range(n):
        r = widths_mm[i] / 2
        c = cells_of(polyline(ctrl_mm[i], spacing=max(cfg.cell_mm / 2, 0.25)), r, cfg.cell_mm, shape)
        cell_ids.append(c)
        owners.append(np.full(len(c), i))
    if not n:
        return [], 0
    cid = np.concatenate(cell_ids)
    own = np.concatenate(owners)
    order = np.lexsort((own, cid))  # by cell, then plan order
    cid, own = cid[order], own[order]
    succ: list[list[int]] = [[] for _ in range(n)]
    barriers: dict[tuple[int, ...], int] = {}
    nodes = n
    edges: set[tuple[int, int]] = set()
    starts = np.flatnonzero(np.r_[True, cid[1:] != cid[:-1]])
    ends = np.r_[starts[1:], len(cid)]
    for s, e in zip(starts, ends, strict=True):
        strokes = own[s:e]
        col = colors[strokes]
        if (col == col[0]).all():
            continue
        cut = np.flatnonzero(col[1:] != col[:-1]) + 1
        runs = np.split(strokes, cut)
        for a, b in zip(runs[:-1], runs[1:], strict=True):
            key = (*a.tolist(), -1, *b.tolist())
            if key in barriers:
                continue
            if len(a) * len(b) <= len(a) + len(b):
                for i in a:
                    for j in b:
                        if (i, j) not in edges:
                            edges.add((int(i), int(j)))
                            succ[int(i)].append(int(j))
                barriers[key] = -1
                continue
            barriers[key] = nodes
            succ.append([int(j) for j in b])
            for i in a:
                succ[int(i)].append(nodes)
            nodes += 1
    return succ, nodes


def order_pass(ctrl_mm: np.ndarray, widths_mm: np.ndarray, colors: np.ndarray, size_mm: tuple[float, float],
               first_color: int = -1, cfg: OrderConfig | None = None) -> list[int]:
    """Indices ``0..N-1`` in painting order (a topological order of the occlusion constraints)."""
    cfg = cfg or OrderConfig()
    n = len(ctrl_mm)
    if n <= 1:
        return list(range(n))
    succ, nodes = constraints(ctrl_mm, widths_mm, colors, size_mm, cfg)
    indeg = np.zeros(nodes, dtype=np.int64)
    for s in succ:
        for j in s:
            indeg[j] += 1
    free: dict[int, list[int]] = {}
    start, end = ctrl_mm[:, 0], ctrl_mm[:, 2]

    def release(node: int) -> None:
        stack = [node]
        while stack:
            v = stack.pop()
            if v >= n:  # a barrier: pass straight through
                for j in succ[v]:
                    indeg[j] -= 1
                    if indeg[j] == 0:
                        stack.append(j)
            else:
                free.setdefault(int(colors[v]), []).append(v)

    for v in range(nodes):
        if indeg[v] == 0:
            release(v)
    out: list[int] = []
    current, pos = first_color, None
    while len(out) < n:
        if not free.get(current):
            current = max(free, key=lambda c: (len(free[c]), -min(free[c])))
        cand = free[current]
        if pos is None:
            k = int(np.argmin(cand))
        else:
            k = int(np.argmin(np.linalg.norm(start[cand] - pos, axis=1)))
        v = cand.pop(k)
        if not cand:
            del free[current]
        out.append(v)
        pos = end[v]
        for j in succ[v]:
            indeg[j] -= 1
            if indeg[j] == 0:
                release(j)
    return out


def color_changes(colors: np.ndarray, order: list[int]) -> int:
    c = np.asarray(colors)[order]
    return int((c[1:] != c[:-1]).sum()) if len(c) else 0
