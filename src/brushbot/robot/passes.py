"""How a compiled job is sequenced: brush passes, the order inside each, and what each prompt asks.

A pass paints every stroke of one brush (a job that replans from a camera: the next
``pass_strokes`` of them, a clean between passes); passes come in the order each brush first appears in the
plan, so a coarse-to-fine plan is painted coarse to fine with one brush change per brush. Inside
a pass the strokes follow :mod:`paint_order` (few colour changes, exact occlusion) or, asked for,
the plan's own order.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from brushbot.core.painting import Painting
from brushbot.robot import pots
from brushbot.robot.brushes import stroke_brushes
from brushbot.robot.calibration import BrushTool
from brushbot.robot.ordering import group_colors
from brushbot.robot.paint_order import OrderConfig, Table, order_pass
from brushbot.robot.plan import Plan, Prompt

if TYPE_CHECKING:
    from brushbot.robot.compiler import CompileOptions


def execution_order(painting: Painting, color_idx: np.ndarray, which: np.ndarray,
                    opts: CompileOptions, n_pots: int) -> list[int]:
    """Stroke indices in painting order: brush passes in the order each brush first appears in
    the plan (coarse to fine for a coarse-to-fine plan), split in passes of ``opts.pass_strokes``
    if given, each pass ordered by ``opts`` (the colour order knows which paints the ``n_pots``
    pots hold from one pass to the next)."""
    mm = painting.canvas.width_mm
    ctrl_mm = painting.ctrl * mm
    brushes = list(dict.fromkeys(int(b) for b in which))
    part = pass_of(which, opts.pass_strokes)
    passes = [(b, n) for b in brushes for n in np.unique(part[which == b])]
    pass_id = np.zeros(len(which), np.int64)
    for k, (b, n) in enumerate(passes):
        pass_id[(which == b) & (part == n)] = k
    order: list[int] = []
    table = Table(pots=n_pots)
    cfg = OrderConfig(pots_weight=opts.pots_weight)
    for k in range(len(passes)):
        idx = np.flatnonzero(pass_id == k)
        if opts.window > 1:
            sub = group_colors(color_idx[idx], opts.window, ctrl_mm[idx])
        elif opts.order == "colour":
            first = int(color_idx[order[-1]]) if order else -1
            later = frozenset(int(c) for c in color_idx[pass_id > k])
            sub, table = order_pass(ctrl_mm[idx], np.asarray(painting.widths)[idx] * mm, color_idx[idx],
                                    (mm, painting.canvas.height_mm), first, cfg, replace(table, later=later))
        else:
            sub = list(range(len(idx)))
        order.extend(int(idx[j]) for j in sub)
    return order


def pass_of(which: np.ndarray, pass_strokes: int) -> np.ndarray:
    """Pass number per stroke inside its brush's strokes (in plan order), ``pass_strokes`` a pass
    (0: one pass per brush)."""
    part = np.zeros(len(which), dtype=np.int64)
    if pass_strokes > 0:
        for b in np.unique(which):
            idx = np.flatnonzero(which == b)
            part[idx] = np.arange(len(idx)) // pass_strokes
    return part


def brush_of_strokes(painting: Painting, brushes: list[BrushTool]) -> np.ndarray:
    """Brush per stroke; a width no brush paints goes to the nearest one (callers that must
    refuse such plans call :func:`brush_check.check_brush` first)."""
    which = stroke_brushes(painting, brushes)
    widths = np.array([b.width_mm for b in brushes])
    w_mm = np.asarray(painting.widths) * painting.canvas.width_mm
    for i in np.flatnonzero(which < 0):
        which[i] = int(np.argmin(np.abs(np.log(widths / w_mm[i]))))
    return which


def describe_prompts(plan: Plan, events: list[pots.PotEvent], upfront: list[pots.PotEvent]) -> None:
    """Fill in what each prompt asks: amounts for the whole job, recipes, which pot to set aside."""
    widths = [b.width_mm for b in plan.brushes]
    plan.ml = pots.job_ml([(u.color, u.length_mm, widths[u.brush]) for u in plan.units if u.kind == "stroke"],
                          [(u.color, widths[u.brush]) for u in plan.units if u.kind == "dip"])
    recipe = dict(zip(sorted(plan.ml), pots.recipes([plan.colors[c] for c in sorted(plan.ml)]), strict=True))
    asked = iter([*upfront, *(e for e in events if e.previous >= 0)])
    for k, u in enumerate(plan.units):
        if u.brush_change:
            plan.prompts[k] = Prompt("brush", k, brush_mm=widths[u.brush])
        elif u.kind == "prompt":
            e = next(asked)
            mix = e.action == "mix"
            plan.prompts[k] = Prompt(e.action, k, e.color, e.pot, plan.ml.get(e.color, 0.0) if mix else 0.0,
                                     recipe.get(e.color, "") if mix else "", e.previous, e.keep)


def prompt_text(plan: Plan, p: Prompt) -> str:
    """What the person is asked to do at a prompt, in one line."""
    if p.kind == "brush":
        return f"put the {p.brush_mm:g} mm brush in the gripper"
    pot, first = p.pot + 1, ""
    if p.previous >= 0:
        prev = plan.colors[p.previous]
        first = (f"cover pot {pot} ({prev}, needed again) and set it aside, then " if p.keep
                 else f"empty and rinse pot {pot} ({prev}, not needed any more), then ")
    name = f"paint {p.color + 1} {plan.colors[p.color]}"
    if p.kind == "restore":
        return f"{first}put the set-aside pot of {name} back as pot {pot}"
    recipe = f" ({p.recipe})" if p.recipe else ""
    return f"{first}mix {p.ml:.0f} ml of {name}{recipe} into pot {pot}"
