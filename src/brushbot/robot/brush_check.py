"""Can the arm's one brush paint this plan? Plans say how wide each stroke is; the calibration says
how wide the brush paints when pressed (``brush_mm``). A tiled plan made of 2.5 mm strokes painted
with a 10 mm brush is a different, smeared picture, and hours of work: refuse it up front.
"""

from __future__ import annotations

import numpy as np

from brushbot.core.painting import Painting
from brushbot.robot.calibration import Calibration
from brushbot.robot.errors import UnreachableError

#: A stroke the brush paints this much wider or narrower (relative) still counts as its own.
TOLERANCE = 0.25


def widths_mm(painting: Painting) -> list[tuple[float, int]]:
    """Distinct stroke widths of the plan (mm, rounded to 0.1) with their stroke counts."""
    w = np.round(np.asarray(painting.widths) * painting.canvas.width_mm, 1)
    vals, counts = np.unique(w, return_counts=True)
    return [(float(v), int(c)) for v, c in zip(vals, counts, strict=True)]


def describe(painting: Painting) -> str:
    parts = [f"{w:g} mm × {n}" for w, n in widths_mm(painting)]
    return ", ".join(parts[:4]) + (f" and {len(parts) - 4} more widths" if len(parts) > 4 else "")


def check_brush(painting: Painting, cal: Calibration) -> None:
    """Raise a one-line error when some strokes need a brush the calibrated one is not."""
    bad = [(w, n) for w, n in widths_mm(painting) if abs(w - cal.brush_mm) > TOLERANCE * cal.brush_mm]
    if not bad:
        return
    n = sum(c for _, c in bad)
    want = ", ".join(f"{w:g} mm" for w, _ in bad[:3])
    raise UnreachableError(
        f"{n} of {len(painting)} strokes need a {want} brush but the calibrated brush paints "
        f"{cal.brush_mm:g} mm (fit that brush and set brush_mm in the calibration, or plan for a "
        f"{cal.brush_mm:g} mm brush); nothing was moved")
