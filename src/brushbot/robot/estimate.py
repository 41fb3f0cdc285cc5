"""Time and material estimates from a compiled plan, using the firmware's own move timing and the
serial link's (link_timing: a round trip only where a move cannot be sent ahead).

The arm's time splits by what it is doing: painting (brush down), travel (brush up between
strokes), dips, cleans and prompts (parking for the human). The human's own time at prompts is not
arm time and the simulator does not spend it; it is estimated apart (:data:`HUMAN_S`) so a time
budget can include it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from brushbot.robot import pots
from brushbot.robot.brushes import dip_ml
from brushbot.robot.link_timing import LinkTiming, sent_ahead, step_times
from brushbot.robot.plan import Plan

#: Seconds a person needs at each kind of prompt (mix a paint, put a set-aside pot back, change
#: the brush): an allowance for budgets, not measured on people.
HUMAN_S = {"mix": 90.0, "restore": 20.0, "brush": 30.0}
#: Names of the time split, in the order tables show them.
SPLIT = ("painting", "travel", "dips", "cleans", "prompts")


def paint_ml(length_mm: float, dips: int, brush_mm: float) -> float:
    """Millilitres of paint to mix for one colour painted with one brush (whole ml)."""
    return pots.paint_ml(length_mm * brush_mm, dips * dip_ml(brush_mm))


@dataclass(frozen=True)
class Estimate:
    total_s: float  #: arm seconds (what the simulator's clock measures)
    step_s: np.ndarray  # (S,) seconds per step, 0 for prompts
    strokes: int
    dips: dict[int, int]
    cleans: dict[int, int]
    strokes_per_color: dict[int, int]
    paint_mm: float
    paint_mm_per_color: dict[int, float]
    prompts: int  #: mixing prompts: a paint to mix or a set-aside pot to put back
    split_s: dict[str, float] = field(default_factory=dict)  #: arm seconds by :data:`SPLIT`
    human_s: float = 0.0  #: the person's allowance at prompts (:data:`HUMAN_S`), not arm time
    mixes: int = 0  #: prompts that mix a paint (each paint once)
    restores: int = 0  #: prompts that put a set-aside pot back
    stops: int = 0  #: times the arm parks for the person to see to the pots (one stop may ask for
    #: several pots; a brush change next to them is the same stop)
    brush_changes: int = 0
    strokes_per_brush: dict[float, int] = field(default_factory=dict)  #: brush width mm → strokes
    link_s: float = 0.0  #: of ``total_s``, the serial round trips where a move cannot be sent
    #: ahead (the simulator's wire spends them too)

    @property
    def job_s(self) -> float:
        """Arm time plus the person's time at prompts: what a time budget is spent on."""
        return self.total_s + self.human_s


def split(plan: Plan, step_s: np.ndarray) -> dict[str, float]:
    """Arm seconds by activity: a stroke unit's brush-up travel counts as travel, the rest of it as
    painting; parks before prompts and brush changes (and the final park) as prompts."""
    out = dict.fromkeys(SPLIT, 0.0)
    for u in plan.units:
        t = step_s[u.start : u.end]
        if u.kind == "stroke":
            travel = sum(float(t[k]) for k in range(len(t)) if plan.steps[u.start + k].kind == "travel")
            out["travel"] += travel
            out["painting"] += float(t.sum()) - travel
        elif u.kind in ("dip", "clean"):
            out[u.kind + "s"] += float(t.sum())
        else:
            out["prompts"] += float(t.sum())
    return out


def pot_stops(plan: Plan) -> int:
    """Times the arm parks for the person to see to the pots: runs of prompts (and their parks)
    with a pot among them."""
    n, stopped = 0, False
    for u in plan.units:
        if u.kind not in ("prompt", "park"):
            stopped = False
        elif u.kind == "prompt" and not u.brush_change and not stopped:
            n, stopped = n + 1, True
    return n


def estimate(plan: Plan) -> Estimate:
    t = step_times(plan)
    strokes = [u for u in plan.units if u.kind == "stroke"]
    per: dict[int, float] = {}
    for u in strokes:
        per[u.color] = per.get(u.color, 0.0) + u.length_mm
    asked = [p.kind for p in plan.prompts.values()]
    brush_changes = sum(1 for u in plan.units if u.brush_change)
    by_brush: dict[float, int] = {}
    for u in strokes:
        w = plan.brushes[u.brush].width_mm if plan.brushes else 0.0
        by_brush[w] = by_brush.get(w, 0) + 1
    human = sum(HUMAN_S.get(k, 0.0) for k in asked) if asked else \
        HUMAN_S["mix"] * sum(1 for u in plan.units if u.kind == "prompt")
    return Estimate(
        total_s=float(t.sum()), step_s=t, strokes=len(strokes), dips=dict(plan.stats["dips"]),
        cleans=dict(plan.stats["cleans"]), strokes_per_color=dict(plan.stats["strokes"]),
        paint_mm=float(sum(u.length_mm for u in strokes)), paint_mm_per_color=per,
        prompts=sum(1 for u in plan.units if u.kind == "prompt") - brush_changes, split_s=split(plan, t), human_s=human,
        mixes=asked.count("mix"), restores=asked.count("restore"), stops=pot_stops(plan), brush_changes=brush_changes,
        strokes_per_brush=by_brush,
        link_s=LinkTiming().round_trip_s * int(sum(s.kind != "prompt" for s in plan.steps) - sent_ahead(plan).sum()),
    )
