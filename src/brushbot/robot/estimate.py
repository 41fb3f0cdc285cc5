"""Time and material estimates from a compiled plan, using the firmware's own move timing."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from brushbot.robot import servo
from brushbot.robot.plan import Plan

#: Paint a pot needs (ml): the painted area under a wet film this thick, what each dip leaves on
#: the brush and the rim, a margin, and enough to cover the brush's dip depth at least.
FILM_MM = 0.1
DIP_ML = 0.15
MARGIN = 1.3
MIN_ML = 3.0


def paint_ml(length_mm: float, dips: int, brush_mm: float) -> float:
    """Millilitres of paint to mix for one colour (rounded up to whole ml)."""
    ml = (length_mm * brush_mm * FILM_MM / 1000.0 + dips * DIP_ML) * MARGIN
    return float(np.ceil(max(MIN_ML, ml)))


#: Round-trip and settling time per command on a 115200-baud link (measured order of magnitude).
#: A stroke's painting steps are queued on the board behind the one before (runner._feed), so
#: they start in the frame after it ends: no round trip.
COMMAND_OVERHEAD_S = 0.015


@dataclass(frozen=True)
class Estimate:
    total_s: float
    step_s: np.ndarray  # (S,) seconds per step, 0 for prompts
    strokes: int
    dips: dict[int, int]
    cleans: dict[int, int]
    strokes_per_color: dict[int, int]
    paint_mm: float
    paint_mm_per_color: dict[int, float]
    prompts: int  #: mixing prompts (one per pot filling: more than the colours when pots are reused)


def step_times(plan: Plan, start_cdeg: tuple[int, ...] = servo.BOOT_CDEG) -> np.ndarray:
    cdeg = np.round(plan.servo * 100).astype(np.int64)
    out = np.zeros(len(plan.steps))
    prev = np.asarray(start_cdeg, dtype=np.int64)
    for k, s in enumerate(plan.steps):
        if s.kind == "prompt":
            continue
        queued = s.kind == "paint"
        out[k] = servo.move_frames(prev, cdeg[k], s.speed) * servo.FRAME_S + (0.0 if queued else COMMAND_OVERHEAD_S)
        prev = cdeg[k]
    return out


def estimate(plan: Plan) -> Estimate:
    t = step_times(plan)
    strokes = [u for u in plan.units if u.kind == "stroke"]
    per: dict[int, float] = {}
    for u in strokes:
        per[u.color] = per.get(u.color, 0.0) + u.length_mm
    return Estimate(
        total_s=float(t.sum()), step_s=t, strokes=len(strokes), dips=dict(plan.stats["dips"]),
        cleans=dict(plan.stats["cleans"]), strokes_per_color=dict(plan.stats["strokes"]),
        paint_mm=float(sum(u.length_mm for u in strokes)), paint_mm_per_color=per,
        prompts=sum(1 for u in plan.units if u.kind == "prompt"),
    )
