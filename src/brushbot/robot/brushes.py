"""The arm's brush set and which brush paints which stroke.

A plan says how wide each stroke is (``width_mm``); the calibration lists the brushes (width, own
tool length, press depth, paint per dip). A stroke is painted with the brush whose width is within
:data:`TOLERANCE` of its own; a width no brush paints is refused before anything moves. With no
brushes in the calibration the set is the calibrated brush plus built-in finer ones, all on the
calibrated tool length until the user measures them.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from brushbot.core.painting import Painting
from brushbot.robot.calibration import Arm, BrushTool, Calibration

#: A stroke the brush paints this much wider or narrower (relative) still counts as its own.
TOLERANCE = 0.25
#: The built-in set, coarse to fine: width (mm) → (press depth mm, painted length per dip mm).
#: Finer brushes press less and carry less paint.
DEFAULT_SET: dict[float, tuple[float, float]] = {10.0: (1.0, 150.0), 5.0: (0.7, 100.0), 2.5: (0.4, 60.0)}
#: Paint one dip leaves on a 10 mm brush and the pot's rim (ml); scales with the brush width.
DIP_ML_10MM = 0.15


def brush_set(cal: Calibration) -> list[BrushTool]:
    """The brushes, widest first: the calibration's own list, else the calibrated brush (its
    width, tool, press and budget) and the built-in widths it is not within tolerance of."""
    if cal.brushes:
        return sorted(cal.brushes, key=lambda b: -b.width_mm)
    out = [BrushTool(cal.brush_mm, cal.arm.tool_mm, cal.press_mm, cal.paint_budget_mm)]
    for w, (press, budget) in DEFAULT_SET.items():
        if abs(w - cal.brush_mm) > TOLERANCE * w:
            out.append(BrushTool(w, cal.arm.tool_mm, press, budget))
    return sorted(out, key=lambda b: -b.width_mm)


def with_brush(cal: Calibration, brush: BrushTool) -> Calibration:
    """The calibration as the kinematics and the compiler see it with this brush in the gripper."""
    arm: Arm = replace(cal.arm, tool_mm=brush.tool_mm)
    return replace(cal, arm=arm, brush_mm=brush.width_mm, press_mm=brush.press_mm,
                   paint_budget_mm=brush.paint_budget_mm)


def match(width_mm: float, brushes: list[BrushTool]) -> int:
    """Index of the brush that paints this width (the nearest within tolerance), -1 if none."""
    best, err = -1, float("inf")
    for i, b in enumerate(brushes):
        e = abs(width_mm - b.width_mm)
        if e <= TOLERANCE * b.width_mm and e < err:
            best, err = i, e
    return best


def stroke_brushes(painting: Painting, brushes: list[BrushTool]) -> np.ndarray:
    """Brush index per stroke ``(N,)`` (-1 where no brush of the set paints its width)."""
    w_mm = np.asarray(painting.widths) * painting.canvas.width_mm
    cache: dict[float, int] = {}
    out = np.empty(len(w_mm), dtype=np.int64)
    for i, w in enumerate(np.round(w_mm, 3)):
        if w not in cache:
            cache[float(w)] = match(float(w), brushes)
        out[i] = cache[float(w)]
    return out


def dip_ml(brush_mm: float) -> float:
    """Paint lost per dip (on the brush and the rim) for a brush this wide."""
    return DIP_ML_10MM * brush_mm / 10.0


def describe(brushes: list[BrushTool]) -> str:
    return ", ".join(f"{b.width_mm:g} mm (tool {b.tool_mm:.0f} mm)" for b in brushes)
