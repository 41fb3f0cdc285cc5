"""Which canvas points and strokes each brush can reach, and where the sheet should lie instead.

A longer tool (the paper's own code assumes a 19.5 cm hand plus a 4 cm brush) moves the reachable
ring of the arm: the near edge of the sheet falls out of reach first. A point counts as reachable
when the brush can both press into it and hover above it (the compiler's down and up moves), at
the brush's own tool length and press depth.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from brushbot.core.brush import Canvas
from brushbot.core.painting import Painting
from brushbot.robot import kinematics
from brushbot.robot.brushes import brush_set, stroke_brushes, with_brush
from brushbot.robot.calibration import BrushTool, Calibration, Paper
from brushbot.robot.compiler import sample_stroke
from brushbot.robot.placement import place

#: Canvas points probed per side when asking whether a whole canvas is reachable.
GRID = 21
#: Sheet shifts tried by :func:`suggest_placement` (mm, in the robot's x and y).
SHIFTS_MM = np.arange(-120.0, 121.0, 5.0)


def reachable_points(cal: Calibration, canvas: Canvas, xy_mm: np.ndarray, brush: BrushTool) -> np.ndarray:
    """``(P,)`` bool: the brush can press into and hover above each canvas point (mm)."""
    c = with_brush(cal, brush)
    touch = place(c, canvas).to_robot(np.asarray(xy_mm, dtype=np.float64).reshape(-1, 2))
    down = kinematics.inverse(c, touch - [0.0, 0.0, c.press_mm]).ok
    up = kinematics.inverse(c, touch + [0.0, 0.0, c.clearance_mm]).ok
    return down & up


def reachable_strokes(painting: Painting, cal: Calibration) -> np.ndarray:
    """``(N,)`` bool per stroke: every waypoint the compiler would follow is reachable with the
    stroke's own brush (strokes no brush paints count as unreachable)."""
    brushes = brush_set(cal)
    which = stroke_brushes(painting, brushes)
    ok = np.zeros(len(painting), dtype=bool)
    mm = painting.canvas.width_mm
    for b in np.unique(which[which >= 0]):
        idx = np.nonzero(which == b)[0]
        pts = [sample_stroke(painting.ctrl[i] * mm, 0.5, 10.0) for i in idx]
        sizes = np.array([len(p) for p in pts])
        good = reachable_points(cal, painting.canvas, np.concatenate(pts), brushes[int(b)])
        ends = np.cumsum(sizes)
        ok[idx] = np.logical_and.reduceat(good, ends - sizes)
    return ok


def grid(canvas: Canvas, n: int = GRID) -> np.ndarray:
    """Probe points ``(n², 2)`` over the canvas (mm), edges included."""
    xs = np.linspace(0.0, canvas.width_mm, n)
    ys = np.linspace(0.0, canvas.height_mm, n)
    return np.stack(np.meshgrid(xs, ys), -1).reshape(-1, 2)


def canvas_reachable(cal: Calibration, canvas: Canvas, brushes: list[BrushTool] | None = None) -> float:
    """Share of the canvas's probe points every brush reaches."""
    pts = grid(canvas)
    ok = np.ones(len(pts), dtype=bool)
    for b in brushes or brush_set(cal):
        ok &= reachable_points(cal, canvas, pts, b)
    return float(ok.mean())


@dataclass(frozen=True)
class PlacementHint:
    """Where to move the sheet (robot frame, mm) so that every brush reaches the whole canvas."""

    dx_mm: float
    dy_mm: float
    paper: Paper

    def __str__(self) -> str:
        parts = []
        if self.dx_mm:
            parts.append(f"{abs(self.dx_mm):g} mm {'away from' if self.dx_mm > 0 else 'toward'} the arm")
        if self.dy_mm:
            parts.append(f"{abs(self.dy_mm):g} mm to the arm's {'left' if self.dy_mm > 0 else 'right'}")
        tl = ", ".join(f"{v:.0f}" for v in self.paper.tl)
        return (f"move the sheet {' and '.join(parts)} (top-left corner at [{tl}] mm) and calibrate again"
                if parts else "the sheet is where it should be")


def shifted(paper: Paper, dx: float, dy: float) -> Paper:
    d = np.array([dx, dy, 0.0])
    tl, tr, bl = (tuple(float(v) for v in np.add(c, d)) for c in (paper.tl, paper.tr, paper.bl))
    return replace(paper, tl=tl, tr=tr, bl=bl)


def suggest_placement(cal: Calibration, canvas: Canvas) -> PlacementHint | None:
    """The smallest sheet shift (robot x and y, 5 mm steps) after which every brush reaches every
    point of the canvas; None when no shift within ±120 mm does (the canvas is too big)."""
    pts = grid(canvas, 11)
    brushes = brush_set(cal)
    shifts = sorted(((dx, dy) for dx in SHIFTS_MM for dy in SHIFTS_MM), key=lambda s: (np.hypot(*s), abs(s[1])))
    for dx, dy in shifts:
        moved = replace(cal, paper=shifted(cal.paper, float(dx), float(dy)))
        if all(reachable_points(moved, canvas, pts, b).all() for b in brushes):
            return PlacementHint(float(dx), float(dy), moved.paper)
    return None
