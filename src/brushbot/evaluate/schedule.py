"""At which stroke counts an evaluation looks at the paintings."""

from __future__ import annotations

#: The paper's human-study columns (and the default grid).
GRID_STROKES = (10, 30, 100, 200, 750)


def checkpoints(total: int, every: int | None = None, extra: tuple[int, ...] = GRID_STROKES) -> list[int]:
    """Stroke counts from 0 to ``total``: every ``every`` strokes, or by default densest where the
    paper's face curves change fastest (every 5 up to 50, every 10 up to 200, every 25 up to 300,
    every 50 after: 39 checkpoints for 750 strokes), plus ``extra`` (the grid columns) and ``total``.
    Face detection dominates the cost, so the checkpoint count sets the evaluation's run time."""
    if total < 0:
        raise ValueError("total must be ≥ 0")
    if every is not None:
        if every < 1:
            raise ValueError("every must be ≥ 1")
        points = set(range(0, total + 1, every))
    else:
        points = set(range(0, min(total, 50) + 1, 5)) | set(range(50, min(total, 200) + 1, 10))
        points |= set(range(200, min(total, 300) + 1, 25)) | set(range(300, total + 1, 50))
    points |= {n for n in extra if n <= total} | {0, total}
    return sorted(points)
