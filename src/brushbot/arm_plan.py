"""A paint job the arm can paint within a time budget: `brushbot paint PHOTO --arm`.

The arm's profile (``robot/arm_profile.py``: the sheet's canvas for the photo's aspect within
every brush's reach, the brush set, arm seconds per stroke of each brush, the fixed time of the
prompts) turns minutes into strokes per brush. The plan is then painted coarse to fine
(``planners/passes.py``): it blocks in with the widest brush and spends the finer ones where the
content mask and faces say.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from brushbot.core.errors import InputError
from brushbot.core.options import option
from brushbot.painter import PaintOptions, PaintResult, paint_image

if TYPE_CHECKING:
    from brushbot.planners.base import Planner, Progress
    from brushbot.planners.passes import BrushPass
    from brushbot.robot.arm_profile import ArmProfile
    from brushbot.robot.calibration import Calibration
    from brushbot.robot.estimate import Estimate

#: Share of the stroke time each brush gets, widest first (renormalised over the brushes a
#: calibration has).
TIME_SHARES = (0.5, 0.3, 0.2)
#: A finer brush is picked up only when every brush of the job gets this many strokes: a short
#: budget spent on three brushes leaves each too few to cover anything (astronaut, 30 min: 162
#: strokes over three brushes, sheet MSE 0.0318, against 0.0178 for 200 strokes of the widest).
MIN_PASS = 100


@dataclass(frozen=True)
class ArmBudget:
    """What the user gives the arm: minutes in all, prompts (mixing, brush changes) included."""

    minutes: float = option(60.0, "With --arm: the job's time budget, mixing and brush changes included.", min=1.0,
                            metavar="MIN")
    shares: tuple[float, ...] = field(default=TIME_SHARES, metadata={"cli": False})


def brush_passes(profile: ArmProfile, budget: ArmBudget) -> tuple[BrushPass, ...]:
    """Strokes per brush: the budget after the fixed time, split over the brushes by
    :attr:`ArmBudget.shares` and divided by each brush's seconds per stroke; the finest brushes
    are left out while any brush would get fewer than :data:`MIN_PASS` strokes."""
    from brushbot.planners.passes import BrushPass

    left = budget.minutes * 60.0 - profile.fixed_s
    if left <= 0:
        need = math.ceil(profile.fixed_s / 60.0) + 1
        raise InputError(f"--minutes {budget.minutes:g} leaves no time for strokes: mixing the paints and changing "
                         f"brushes take about {profile.fixed_s / 60:.0f} min; give --minutes {need} or more, or "
                         "fewer paints (-k)")
    width_mm = profile.sheet_mm[0]
    for n in range(len(profile.brushes_mm), 0, -1):  # the finest brush goes first when the time is short
        shares = (list(budget.shares[:n]) + [0.0] * max(0, n - len(budget.shares)))[:n]
        total = sum(shares) or 1.0
        counts = [int(left * s / total / cost) for s, cost in zip(shares, profile.stroke_s[:n], strict=True)]
        if n == 1 or min(counts) >= MIN_PASS:
            return tuple(BrushPass(width=b / width_mm, strokes=k)
                         for b, k in zip(profile.brushes_mm[:n], counts, strict=True))
    raise AssertionError("unreachable")


def arm_options(base: PaintOptions, aspect: float, budget: ArmBudget,
                calibration: Calibration | None = None) -> tuple[PaintOptions, ArmProfile]:
    """``base`` made into a plan for the arm (``calibration``: the saved one, else the built-in
    arm): the sheet's width and the brush passes for the budget; with the profile it was made from.
    (Fewer paints than 10 to spare the pots measured worse: on 16 photos with people, 6 paints as
    the arm's 6 pots gave a face on 1 of 16 sheets and MSE 0.0084, 10 paints 4 and 0.0058.)"""
    from brushbot.robot.arm_profile import arm_profile, load_or_builtin

    cal = calibration if calibration is not None else load_or_builtin()
    try:
        profile = arm_profile(cal, aspect, base.colors)
    except ValueError as exc:
        raise InputError(f"--arm: {exc}") from None
    passes = brush_passes(profile, budget)
    if not any(p.strokes for p in passes):
        raise InputError(f"--minutes {budget.minutes:g} leaves time for no stroke; give more minutes")
    return replace(base, width_mm=profile.sheet_mm[0], passes=passes), profile


#: A plan whose estimated job time is off the budget by more than this share is made again with
#: its strokes scaled to fit (the profile prices strokes from a synthetic pass, ±11 %).
FIT = 0.05
#: Plans made again at most (the time a stroke costs changes a little with the strokes' number:
#: dips, cleans and pots put back are shared by fewer or more strokes).
REFITS = 3


@dataclass
class ArmPlan:
    """A plan for the arm with its exact estimate and the profile it was budgeted with."""

    result: PaintResult
    estimate: Estimate
    profile: ArmProfile
    budget: ArmBudget


def plan_for_arm(image: np.ndarray, planner: Planner, base: PaintOptions, budget: ArmBudget, *,
                 calibration: Calibration | None = None, progress: Progress | None = None,
                 meta: dict[str, Any] | None = None) -> ArmPlan:
    """Plan ``image`` for the arm within ``budget``: from the profile's prices, then, while the
    compiled job's estimate misses the budget by more than :data:`FIT` (at most :data:`REFITS`
    times), again with every brush's strokes scaled by the time left for strokes over the time
    they took."""
    from brushbot.robot.arm_profile import arm_estimate, load_or_builtin

    cal = calibration if calibration is not None else load_or_builtin()
    h, w = image.shape[:2]
    opts, profile = arm_options(base, h / w, budget, cal)
    result = paint_image(image, planner, opts, progress=progress, meta=meta)
    est = arm_estimate(result.painting, cal)
    target = budget.minutes * 60.0
    for _ in range(REFITS):
        if abs(est.job_s - target) <= FIT * target:
            break
        fixed = est.split_s["prompts"] + est.human_s
        scale = max(0.0, target - fixed) / max(est.job_s - fixed, 1e-9)
        opts = replace(opts, passes=tuple(replace(p, strokes=int(p.strokes * scale)) for p in opts.passes))
        if not any(p.strokes for p in opts.passes):
            break
        result = paint_image(image, planner, opts, progress=progress, meta=meta)
        est = arm_estimate(result.painting, cal)
    return ArmPlan(result, est, profile, budget)
