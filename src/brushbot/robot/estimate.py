"""Time and material estimates from a compiled plan, using the firmware's own move timing."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from brushbot.robot import servo
from brushbot.robot.plan import Plan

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
    return Estimate(
        total_s=float(t.sum()), step_s=t, strokes=len(strokes), dips=dict(plan.stats["dips"]),
        cleans=dict(plan.stats["cleans"]), strokes_per_color=dict(plan.stats["strokes"]),
        paint_mm=float(sum(u.length_mm for u in strokes)),
    )
