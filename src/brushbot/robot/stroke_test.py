"""The test sheet `robot stroke-test` paints: one stroke per press depth, each after its own dip,
and a long run of strokes from a single dip, so a photo shows how wide the brush paints at each
press and how far one dip goes (camera/stroke_fit.py measures both).

The sheet is the canvas (sheet millimetres throughout). Press rows lie on the left, the long run
on the right.

The arm does not hold a commanded depth exactly: each joint lands on whole servo ticks (0.05°,
about 0.2 mm at the tip), so the tip's depth wanders by ±0.2 mm along a stroke, wherever the
waypoints are. The sheet therefore carries, for every press stroke, the depth the tip really
reaches along it, worked out from the plan's joint angles as the firmware moves them.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace

import numpy as np

from brushbot.core.brush import Brush, Canvas
from brushbot.core.painting import Painting, PaletteColor
from brushbot.robot import kinematics, servo
from brushbot.robot.calibration import Calibration
from brushbot.robot.compiler import CompileOptions, compile_plan
from brushbot.robot.errors import UnreachableError
from brushbot.robot.estimate import estimate
from brushbot.robot.journal import Journal
from brushbot.robot.link import Link
from brushbot.robot.link_timing import streamed_frames
from brushbot.robot.placement import place
from brushbot.robot.plan import Plan
from brushbot.robot.runner import Runner, RunnerUI

#: Press depths tried (mm below the sheet's surface), one stroke each.
DEPTHS = (0.0, 0.25, 0.5, 0.75, 1.0, 1.4, 1.8, 2.4, 3.0)
ROW_MM = 14.0  #: spacing of the strokes
PRESS_X = (10.0, 70.0)  #: where the press strokes run (sheet mm)
RUN_X = (90.0, 190.0)  #: where the long run's strokes run
RUN_STROKES = 9  #: strokes of the long run (9 × 100 mm from one dip)
TOP_MM = 12.0  #: the first row's height on the sheet
#: The test paint: any dark colour reads well against white paper (this is what the prompt shows).
INK_RGB = (0.12, 0.23, 0.58)
#: Joint steps (degrees) the tip's depth is followed in between two servo frames (about a tick).
FOLLOW_DEG = 0.05


@dataclass(frozen=True)
class TestSheet:
    """Where each test stroke is (sheet mm), and what was pressed."""

    width_mm: float
    height_mm: float
    rows_y: tuple[float, ...]  #: press stroke i at height rows_y[i]
    depths: tuple[float, ...]
    run_y: tuple[float, ...]  #: long-run strokes, painted in this order from one dip
    run_press_mm: float
    brush_mm: float  #: the calibrated brush's width: the strokes are planned for it, so it paints them
    #: per press stroke, ``(K, 3)``: where the tip is on the sheet (x, y mm) and how deep (mm)
    reached: tuple[np.ndarray, ...] = ()


def layout(cal: Calibration) -> TestSheet:
    w, h = cal.paper.width_mm, cal.paper.height_mm
    rows = tuple(TOP_MM + ROW_MM * i for i in range(max(len(DEPTHS), RUN_STROKES)))
    need = (RUN_X[1] + PRESS_X[0], rows[-1] + TOP_MM)
    if w < need[0] or h < need[1]:
        raise UnreachableError(f"the stroke test needs a sheet of at least {need[0]:.0f} × {need[1]:.0f} mm; "
                               f"the calibrated one is {w:.0f} × {h:.0f} mm")
    sheet = TestSheet(w, h, rows[: len(DEPTHS)], DEPTHS, rows[:RUN_STROKES], cal.press_mm, cal.brush_mm)
    press = [reached_depth(compile_plan(p, c, CompileOptions(paint_budget_mm=1e9)), c) for p, c in _jobs(sheet, cal)]
    return replace(sheet, reached=tuple(press[: len(DEPTHS)]))


def reached_depth(plan: Plan, cal: Calibration) -> np.ndarray:
    """Sheet x, y (mm) and depth below the sheet (mm) of the tip along a plan's brush-down stretch,
    ``(K, 3)``: the firmware's frames of each move (link_timing.streamed_frames), the servos
    sweeping straight from one frame's angles to the next, through their tick quantisation and
    the calibrated arm."""
    down = {k for k, s in enumerate(plan.steps) if s.kind in ("down", "paint", "up")}
    moves = [f for k, f in streamed_frames(plan) if k in down]
    path = np.concatenate([moves[0][:1], *(f[1:] for f in moves)])
    n = np.maximum(1, np.ceil(np.abs(np.diff(path, axis=0)).max(axis=1) / 100.0 / FOLLOW_DEG)).astype(int)
    swept = np.concatenate([path[:1], *(np.round(a + (b - a) * (np.arange(1, k + 1) / k)[:, None]).astype(np.int64)
                                        for a, b, k in zip(path[:-1], path[1:], n, strict=True))])
    tips = kinematics.forward(cal, servo.ticks_to_deg(servo.cdeg_to_ticks(swept)))
    p = cal.paper
    sheet = place(cal, Canvas(width_mm=p.width_mm, aspect=p.height_mm / p.width_mm))
    uv = sheet.to_canvas(tips)
    depth = sheet.surface(uv) - sheet.height_above(tips)
    return np.concatenate([uv, depth[:, None]], axis=1)


def _painting(sheet: TestSheet, ys: tuple[float, ...], x: tuple[float, float]) -> Painting:
    w = sheet.width_mm
    pts = np.array([[[x[0], y], [(x[0] + x[1]) / 2, y], [x[1], y]] for y in ys]) / w
    n = len(ys)
    ink = PaletteColor(INK_RGB, 1.0)
    return Painting.from_arrays(Canvas(w, sheet.height_mm / w), Brush(width=sheet.brush_mm / w, max_length=120.0 / w),
                                pts, np.tile(INK_RGB, (n, 1)), color=np.zeros(n, int), palette=[ink])


def _jobs(sheet: TestSheet, cal: Calibration) -> list[tuple[Painting, Calibration]]:
    """The press strokes, one job each (its own dip), then the long run as one job."""
    jobs = [(_painting(sheet, (y,), PRESS_X), replace(cal, press_mm=d)) for y, d in zip(sheet.rows_y, sheet.depths,
                                                                                         strict=True)]
    return [*jobs, (_painting(sheet, sheet.run_y, RUN_X), cal)]


def paint(sheet: TestSheet, cal: Calibration, link: Link, ui: RunnerUI) -> None:
    """Paint the test sheet: each press stroke from a fresh dip, then the long run from one dip."""
    for painting, c in _jobs(sheet, cal):
        plan = compile_plan(painting, c, CompileOptions(paint_budget_mm=1e9))  # one dip per job
        scratch = Journal("", "", None, c.sha256(), "", {}, len(plan.steps), path=os.devnull)
        Runner(plan, painting, c, CompileOptions(), link, scratch, ui, estimate(plan).step_s).run()
