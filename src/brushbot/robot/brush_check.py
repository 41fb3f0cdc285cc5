"""Can the arm's brushes paint this plan? Plans say how wide each stroke is; the calibration's brush
set says which widths the arm paints (:mod:`brushbot.robot.brushes`). A plan of 1 mm strokes
painted with a 2.5 mm brush is a different, smeared picture, and hours of work: refuse it up front.
"""

from __future__ import annotations

import shlex
from pathlib import Path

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
    """The command that makes a plan this arm can paint, for the plan's own photo: its recorded
    path, else its recorded file name where that names a file here, else a placeholder to fill."""
    return f"make one it can with: brushbot paint {photo_argument(painting.meta)} --arm"


def photo_argument(meta: dict) -> str:
    """The photo as a shell argument: ``source_path`` as recorded; a ``source`` name that is a file in
    the working folder; ``PATH/TO/<name>`` for a name found elsewhere; ``PHOTO`` when none is recorded."""
    if meta.get("source_path"):
        return shlex.quote(str(meta["source_path"]))
    name = str(meta.get("source") or "")
    if not name:
        return "PHOTO"
    return shlex.quote(name) if Path(name).is_file() else f"PATH/TO/{shlex.quote(name)}"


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
