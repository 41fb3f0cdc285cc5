"""Paint a brush pass in an order with few colour changes and short travel, where occlusion allows.

Strokes are opaque, so swapping two strokes changes the picture only where they overlap in
different colours. Each stroke's footprint (its full width along the curve) is rasterised on a
grid of ``cell_mm`` cells, conservatively (a cell counts if the footprint may touch it). Within each cell
the strokes that cover it, in plan order, form runs of one colour; every run must be painted after
the run before it. Those constraints (linked through one barrier node per run change, so they stay
linear in size) are the only ones: a greedy topological order then keeps the colour on the brush
as long as any stroke of it is free, nearest stroke first, and otherwise switches to the colour
with the most free strokes, a paint that is not in a pot (the person must set a pot aside and put
it back, or mix it) counting them divided by 1 + :attr:`OrderConfig.pots_weight`. The picture is
exactly the plan's: counting only part of each width as covering (so grazing strokes could swap)
saved few cleans for a visible change in the picture.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from brushbot.core.geometry import bezier_points


@dataclass(frozen=True)
class OrderConfig:
    cell_mm: float = 1.0  #: occlusion grid (smaller: fewer false overlaps, slower)
    #: At a colour change a paint not in a pot counts its free strokes divided by 1 + this
    #: (0: pots are ignored; ``inf``: a paint in a pot is taken while one has a free stroke).
    pots_weight: float = 0.0


@dataclass(frozen=True)
class Table:
    """The paints in the pots as a pass starts (least recently used first) and the pots there are."""

    pots: int
    held: tuple[int, ...] = ()
    later: frozenset[int] = frozenset()  #: paints later passes use (kept on the table rather)

    def bring(self, color: int, remaining: dict[int, int]) -> Table:
        """The table once ``color`` is painted: it moves to the end, and if it was not on a full
        table the paint given up is one this pass needs least (none left, not needed later first)."""
        held = [c for c in self.held if c != color]
        if color not in self.held and len(held) >= self.pots:
            out = min(range(len(held)), key=lambda k: (remaining.get(held[k], 0), held[k] in self.later, k))
            del held[out]
        return replace(self, held=(*held, color))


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
               first_color: int = -1, cfg: OrderConfig | None = None,
               table: Table | None = None) -> tuple[list[int], Table]:
    """Indices ``0..N-1`` in painting order (a topological order of the occlusion constraints),
    and the pots' table after the pass (``table``: as it starts; none: pots are not counted)."""
    cfg = cfg or OrderConfig()
    table = table or Table(pots=10**9)
    n = len(ctrl_mm)
    if n <= 1:
        for c in colors:
            table = table.bring(int(c), {})
        return list(range(n)), table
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
    remaining = {int(c): int(k) for c, k in zip(*np.unique(colors, return_counts=True), strict=True)}

    def worth(c: int) -> tuple[float, int, int]:
        off = c not in table.held and len(table.held) >= table.pots
        return len(free[c]) / (1.0 + cfg.pots_weight * off), len(free[c]), -min(free[c])

    out: list[int] = []
    current, pos = first_color, None
    while len(out) < n:
        if not free.get(current):
            current = max(free, key=worth)
        if not table.held or table.held[-1] != current:
            table = table.bring(current, remaining)
        cand = free[current]
        if pos is None:
            k = int(np.argmin(cand))
        else:
            k = int(np.argmin(np.linalg.norm(start[cand] - pos, axis=1)))
        v = cand.pop(k)
        if not cand:
            del free[current]
        out.append(v)
        remaining[current] -= 1
        pos = end[v]
        for j in succ[v]:
            indeg[j] -= 1
            if indeg[j] == 0:
                release(j)
    return out, table


def color_changes(colors: np.ndarray, order: list[int]) -> int:
    c = np.asarray(colors)[order]
    return int((c[1:] != c[:-1]).sum()) if len(c) else 0
