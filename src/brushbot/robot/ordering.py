"""Optional reordering: fewer cleanings by grouping colours inside windows, shorter travel.

Reordering changes which stroke covers which, so it is opt-in and bounded by a window of W
strokes (the planned order is kept across windows, so coarse-to-fine structure survives).
"""

from __future__ import annotations

import numpy as np


def group_colors(colors: np.ndarray, window: int, ctrl: np.ndarray | None = None) -> list[int]:
    """Stroke indices in execution order.

    ``window`` ≤ 1 keeps the planned order. Otherwise each window of ``window`` strokes is sorted
    by colour, starting with the colour the brush already carries, and (given ``ctrl``) each colour
    run inside a window is ordered greedily by travel distance.
    """
    n = len(colors)
    if window <= 1 or n == 0:
        return list(range(n))
    order: list[int] = []
    current = -2
    for start in range(0, n, window):
        idx = list(range(start, min(n, start + window)))
        first_use = {}
        for i in idx:
            first_use.setdefault(int(colors[i]), i)
        keys = sorted(first_use, key=lambda c: (c != current, first_use[c]))
        for c in keys:
            run = [i for i in idx if int(colors[i]) == c]
            if ctrl is not None:
                run = nearest_neighbour(run, ctrl, order[-1] if order else None)
            order.extend(run)
        current = int(colors[order[-1]])
    return order


def nearest_neighbour(run: list[int], ctrl: np.ndarray, prev: int | None) -> list[int]:
    """Greedy travel order: always go to the stroke whose start is nearest the brush."""
    if len(run) <= 1:
        return run
    left = list(run)
    pos = ctrl[prev, 2] if prev is not None else ctrl[left[0], 0]
    out = []
    while left:
        starts = np.array([ctrl[i, 0] for i in left])
        k = int(np.argmin(np.linalg.norm(starts - pos, axis=1)))
        i = left.pop(k)
        out.append(i)
        pos = ctrl[i, 2]
    return out


def travel_length(order: list[int], ctrl: np.ndarray) -> float:
    """Brush-up travel between consecutive strokes (canvas units)."""
    if len(order) < 2:
        return 0.0
    o = np.asarray(order)
    return float(np.linalg.norm(ctrl[o[1:], 0] - ctrl[o[:-1], 2], axis=1).sum())
