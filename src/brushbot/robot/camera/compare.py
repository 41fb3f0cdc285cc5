"""The photographed canvas against the one the plan expected at the same point of the job."""

from __future__ import annotations

import numpy as np

from brushbot.core.painting import Painting
from brushbot.render.export import blank_canvas, draw_strokes
from brushbot.robot.plan import Plan


def strokes_painted(plan: Plan, painting: Painting, done: int, skipped: list[int]) -> np.ndarray:
    """Indices into ``painting`` of the strokes finished by step ``done``, in the order painted."""
    out = [u.stroke for u in plan.units if u.kind == "stroke" and u.end <= done
           and int(painting.ids[u.stroke]) not in skipped]
    return np.asarray(out, dtype=np.int64)


def expected_canvas(painting: Painting, painted: np.ndarray, width_px: int) -> np.ndarray:
    """What the canvas should look like with these strokes on it (float RGB in [0, 1])."""
    canvas = blank_canvas(painting, width_px)
    draw_strokes(canvas, painting.ctrl[painted], painting.rgb[painted], painting.widths[painted] / 2, width_px)
    return canvas.astype(np.float32) / 255.0


def crop_canvas(sheet: np.ndarray, px_per_mm: float, sheet_mm: tuple[float, float],
                canvas_mm: tuple[float, float]) -> np.ndarray:
    """The canvas's part of a rectified sheet (the canvas is centred on the sheet)."""
    x0 = int(round((sheet_mm[0] - canvas_mm[0]) / 2 * px_per_mm))
    y0 = int(round((sheet_mm[1] - canvas_mm[1]) / 2 * px_per_mm))
    w, h = int(round(canvas_mm[0] * px_per_mm)), int(round(canvas_mm[1] * px_per_mm))
    return sheet[y0 : y0 + h, x0 : x0 + w]
