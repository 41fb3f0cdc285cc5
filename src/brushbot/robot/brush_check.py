"""Can the arm's brushes paint this plan? Plans say how wide each stroke is; the calibration's brush
set says which widths the arm paints (:mod:`brushbot.robot.brushes`). A plan of 1 mm strokes
painted with a 2.5 mm brush is a different, smeared picture, and hours of work: refuse it up front.
"""

from __future__ import annotations

import numpy as np

from brushbot.core.painting import Painting
from brushbot.robot.brushes import TOLERANCE, brush_set, stroke_brushes
from brushbot.robot.calibration import Calibration
from brushbot.robot.errors import UnreachableError

__all__ = ["TOLERANCE", "check_brush", "describe", "remake_hint", "widths_mm"]


def widths_mm(painting: Painting) -> list[tuple[float, int]]:
    """Distinct stroke widths of the plan (mm, rounded to 0.1) with their stroke counts."""
    w = np.round(np.asarray(painting.widths) * painting.canvas.width_mm, 1)
    vals, counts = np.unique(w, return_counts=True)
    return [(float(v), int(c)) for v, c in zip(vals, counts, strict=True)]


def describe(painting: Painting) -> str:
    parts = [f"{w:g} mm × {n}" for w, n in widths_mm(painting)]
    return ", ".join(parts[:4]) + (f" and {len(parts) - 4} more widths" if len(parts) > 4 else "")


def remake_hint(painting: Painting) -> str:
    """The command that makes a plan this arm can paint, from the plan's own photo when known."""
    photo = str(painting.meta.get("source_path") or painting.meta.get("source") or "PHOTO")
    return f"make one it can with: brushbot paint {photo} --arm"


def check_brush(painting: Painting, cal: Calibration) -> None:
    """Raise a one-line error when some strokes need a brush the set does not hold."""
    brushes = brush_set(cal)
    idx = stroke_brushes(painting, brushes)
    if (idx >= 0).all():
        return
    w = np.round(np.asarray(painting.widths)[idx < 0] * painting.canvas.width_mm, 1)
    want = ", ".join(f"{v:g} mm" for v in np.unique(w)[:3])
    have = ", ".join(f"{b.width_mm:g}" for b in brushes)
    raise UnreachableError(
        f"{int((idx < 0).sum())} of {len(painting)} strokes need a {want} brush but the arm's brushes "
        f"paint {have} mm (add that brush to the calibration's brushes, or {remake_hint(painting)}); "
        "nothing was moved")
