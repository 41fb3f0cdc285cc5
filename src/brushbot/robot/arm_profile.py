"""What a planner needs to know about the arm to plan a job it can paint within a time budget.

The planner (``brushbot paint --arm``) asks once for an :class:`ArmProfile`: the canvas the arm
paints for the photo's aspect, its brushes, and what a stroke of each brush costs in arm seconds.
Per-stroke costs come from the real compiler and timing model, run on a synthetic pass of strokes
of each brush (random places, the typical length of that brush's strokes, the job's number of
paints, painted in the default order). Once the plan is made, :func:`arm_estimate` gives its exact
time and :func:`reachable_strokes` what the arm can reach, so nothing is dropped silently.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from brushbot.core.brush import Brush, Canvas
from brushbot.core.painting import Painting, PaletteColor
from brushbot.robot import calibration as calib
from brushbot.robot.brushes import brush_set
from brushbot.robot.calibration import BrushTool, Calibration
from brushbot.robot.compiler import CompileOptions, compile_plan
from brushbot.robot.estimate import HUMAN_S, Estimate, estimate
from brushbot.robot.reach import canvas_reachable, reachable_strokes

__all__ = ["ArmProfile", "arm_estimate", "arm_profile", "fitting_sheet", "load_or_builtin",
           "reachable_strokes"]

#: Mean stroke length per mm of brush width: 4.2 on the 200-stroke astronaut plan (10 mm brush,
#: mean 42 mm, limit 100 mm); a planner's finer strokes are shorter in the same proportion.
LENGTH_PER_WIDTH = 4.2
#: Strokes per brush in the synthetic pass that prices a stroke.
SAMPLE = 150
#: Smallest canvas side worth painting (mm).
MIN_SIDE_MM = 40.0


@dataclass(frozen=True)
class ArmProfile:
    """The arm as a planner sees it (all arm seconds from the firmware's timing model)."""

    sheet_mm: tuple[float, float]  #: (width, height) of the canvas for a photo of this aspect
    brushes_mm: tuple[float, ...]  #: the brush set, widest first
    stroke_s: tuple[float, ...]  #: seconds one stroke of each brush costs on average, travel,
    #: its share of dips and of cleans included
    fixed_s: float  #: seconds that do not scale with strokes: parking for the prompts (mixing the
    #: paints, changing brushes) and the person's time there (:data:`estimate.HUMAN_S`)

    def seconds(self, strokes_per_brush: tuple[int, ...]) -> float:
        """Predicted job time for so many strokes of each brush."""
        return self.fixed_s + float(np.dot(self.stroke_s, strokes_per_brush))


def load_or_builtin() -> Calibration:
    """The saved calibration, else the built-in arm."""
    return calib.load(None)


def fitting_sheet(cal: Calibration, aspect: float) -> tuple[float, float]:
    """The largest canvas (width, height mm; ``aspect`` = height / width) that fits the calibrated
    sheet, centred as the compiler places it, and that every brush reaches everywhere."""
    if not 0.01 < aspect < 100:
        raise ValueError(f"unreasonable aspect ratio {aspect}")
    w_max = min(cal.paper.width_mm, cal.paper.height_mm / aspect)
    brushes = brush_set(cal)

    def ok(w: float) -> bool:
        return canvas_reachable(cal, Canvas(w, aspect), brushes) >= 1.0

    if ok(w_max):
        return _rounded(w_max, aspect)
    lo, hi = min(MIN_SIDE_MM, MIN_SIDE_MM / aspect), w_max
    if not ok(lo):
        return _rounded(0.0, aspect)
    while hi - lo > 0.5:
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return _rounded(lo, aspect)


def _rounded(w: float, aspect: float) -> tuple[float, float]:
    w = float(np.floor(w * 10) / 10)
    return (w, round(w * aspect, 1))


def synthetic_pass(canvas: Canvas, brush_mm: float, paints: int, n: int | None = None, seed: int = 0) -> Painting:
    """``n`` strokes of one brush at random places and directions, of that brush's typical length,
    in ``paints`` paints laid out in regions as a photo's are (each stroke takes the paint of the
    nearest of ``paints`` random region centres, one stroke in five a random paint)."""
    n = SAMPLE if n is None else n
    rng = np.random.default_rng(seed)
    length = LENGTH_PER_WIDTH * brush_mm / canvas.width_mm  # canvas units
    size = np.array([1.0, canvas.aspect])
    margin = np.minimum(length / 2 + brush_mm / canvas.width_mm, size / 2 - 1e-3)
    mid = rng.uniform(margin, size - margin, (n, 2))
    ang = rng.uniform(0, np.pi, n)
    half = 0.5 * length * np.stack([np.cos(ang), np.sin(ang)], 1)
    bend = rng.normal(0, 0.1 * length, (n, 2))
    ctrl = np.stack([mid - half, mid + bend, mid + half], 1)
    ctrl = np.clip(ctrl, 0.0, size)
    k = max(1, paints)
    pal = [PaletteColor(tuple(rng.random(3)), 1 / k) for _ in range(k)]
    centres = rng.uniform(0, 1, (k, 2)) * size
    col = np.argmin(((mid[:, None] - centres[None]) ** 2).sum(-1), 1)
    odd = rng.random(n) < 0.2
    col[odd] = rng.integers(0, k, int(odd.sum()))
    width = brush_mm / canvas.width_mm
    return Painting.from_arrays(canvas, Brush(width=width, max_length=1.0), ctrl,
                                np.array([pal[c].rgb for c in col]), color=col, palette=pal,
                                widths=np.full(n, width))


def _stroke_cost(cal: Calibration, canvas: Canvas, brush: BrushTool, paints: int) -> tuple[float, float]:
    """(seconds per stroke, seconds per park for a prompt) from a compiled synthetic pass."""
    plan = compile_plan(synthetic_pass(canvas, brush.width_mm, paints), cal, CompileOptions())
    est = estimate(plan)
    per_stroke = sum(est.split_s[k] for k in ("painting", "travel", "dips", "cleans")) / est.strokes
    parks = sum(1 for u in plan.units if u.kind == "prompt") + 1  # and the final park
    return per_stroke, est.split_s["prompts"] / parks


def arm_profile(cal: Calibration, aspect: float, paints: int) -> ArmProfile:
    """The arm's canvas for a photo of this ``aspect`` (height / width), its brushes and what a
    stroke of each costs, for a job in ``paints`` paints."""
    sheet = fitting_sheet(cal, aspect)
    if sheet[0] <= 0:
        raise ValueError("no canvas of this aspect fits the sheet within the arm's reach")
    canvas = Canvas(sheet[0], sheet[1] / sheet[0])
    brushes = brush_set(cal)
    costs = [_stroke_cost(cal, canvas, b, paints) for b in brushes]
    park_s = float(np.mean([c[1] for c in costs]))
    restores = max(0, paints - len(cal.pots)) * (len(brushes) - 1)  # each later pass swaps pots again
    prompts = paints + restores + len(brushes)  # mixes, restores, brush changes and the final park
    human = paints * HUMAN_S["mix"] + restores * HUMAN_S["restore"] + (len(brushes) - 1) * HUMAN_S["brush"]
    return ArmProfile(sheet_mm=sheet, brushes_mm=tuple(b.width_mm for b in brushes),
                      stroke_s=tuple(round(c[0], 2) for c in costs), fixed_s=round(prompts * park_s + human, 1))


def arm_estimate(painting: Painting, cal: Calibration, opts: CompileOptions | None = None) -> Estimate:
    """The finished plan's exact estimate (``job_s``: arm time plus the person's at prompts);
    raises :class:`~brushbot.robot.errors.UnreachableError` when the arm cannot paint it."""
    return estimate(compile_plan(painting, cal, opts))
