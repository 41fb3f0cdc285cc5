"""Plan compiler: chord error, dips by paint budget, cleans on colour change, grouping, pots."""

from __future__ import annotations

import numpy as np
import pytest

from brushbot.core.brush import Brush, Canvas
from brushbot.core.geometry import bezier_points
from brushbot.core.painting import Painting, PaletteColor
from brushbot.robot import pots
from brushbot.robot.calibration import Calibration
from brushbot.robot.compiler import CompileOptions, compile_plan, sample_stroke
from brushbot.robot.errors import UnreachableError
from brushbot.robot.estimate import estimate
from brushbot.robot.ordering import group_colors, travel_length
from brushbot.robot.plan import Start


def painting(colors: list[int], seed: int = 0, n_pal: int = 4) -> Painting:
    rng = np.random.default_rng(seed)
    n = len(colors)
    p0 = rng.uniform(0.1, 0.9, (n, 1, 2))
    ctrl = np.concatenate([p0, p0 + rng.normal(0, 0.1, (n, 2, 2))], 1).clip(0.03, 0.97)
    pal = [PaletteColor(tuple(rng.random(3)), 1 / n_pal) for _ in range(n_pal)]
    col = np.asarray(colors)
    return Painting.from_arrays(Canvas(200.0, 1.0), Brush(), ctrl, np.array([pal[c].rgb for c in col]),
                                color=col, palette=pal)


def test_sampling_keeps_chord_error_under_half_a_millimetre() -> None:
    rng = np.random.default_rng(1)
    for _ in range(50):
        ctrl = rng.uniform(0, 100, (3, 2))
        pts = sample_stroke(ctrl, 0.5, 10.0)
        dense = bezier_points(ctrl, np.linspace(0, 1, 4001))
        # distance from each dense curve point to the polyline
        a, b = pts[:-1], pts[1:]
        ab = b - a
        t = np.clip(((dense[:, None] - a) * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-12), 0, 1)
        d = np.linalg.norm(dense[:, None] - (a + t[..., None] * ab), axis=-1).min(axis=1)
        assert d.max() <= 0.5 + 1e-9
        assert np.linalg.norm(np.diff(pts, axis=0), axis=1).max() <= 10.0 + 1e-9


def test_dips_follow_the_paint_budget() -> None:
    p = painting([0] * 12)
    lengths = p.lengths() * 200.0
    small = compile_plan(p, Calibration(), CompileOptions(paint_budget_mm=1.0))
    big = compile_plan(p, Calibration(), CompileOptions(paint_budget_mm=1e6))
    assert small.stats["dips"][0] == 12  # every stroke overruns a 1 mm budget
    assert big.stats["dips"][0] == 1
    mid = compile_plan(p, Calibration(), CompileOptions(paint_budget_mm=float(lengths.sum() / 3)))
    assert 2 <= mid.stats["dips"][0] <= 6
    # each dip comes before a stroke, in the colour's pot
    for u in mid.units:
        if u.kind == "dip":
            assert mid.units[mid.units.index(u) + 1].kind == "stroke"


def test_clean_on_every_colour_change_and_grouping_cuts_cleans() -> None:
    colors = [0, 1, 0, 1, 2, 0, 2, 1, 0, 1, 2, 2]
    p = painting(colors)
    plan = compile_plan(p, Calibration(), CompileOptions(order="plan"))
    changes = sum(1 for a, b in zip(colors, colors[1:], strict=False) if a != b)
    assert sum(plan.stats["cleans"].values()) == changes + 1  # and once at the end
    kinds = [u.kind for u in plan.units]
    for i, u in enumerate(plan.units):  # a stroke of a new colour is preceded by clean → dip
        if u.kind == "stroke" and i > 0:
            prev = [x for x in plan.units[:i] if x.kind == "stroke"]
            if prev and prev[-1].color != u.color:
                assert "clean" in kinds[plan.units.index(prev[-1]):i]
    grouped = compile_plan(p, Calibration(), CompileOptions(window=12))
    assert sum(grouped.stats["cleans"].values()) == 3
    assert sorted(grouped.order) == list(range(12))


def test_group_colors_window_and_travel() -> None:
    colors = np.array([0, 1, 0, 1, 0, 1])
    assert group_colors(colors, 1) == list(range(6))
    assert group_colors(colors, 3) == [0, 2, 1, 3, 5, 4]  # continue with the colour on the brush
    rng = np.random.default_rng(0)
    ctrl = rng.uniform(0, 1, (30, 3, 2))
    nn = group_colors(np.zeros(30, int), 30, ctrl)
    assert travel_length(nn, ctrl) < travel_length(list(range(30)), ctrl)


def test_pots_are_reused_by_next_use() -> None:
    # three pots, four colours: colour 3 evicts the colour used again latest (2)
    assert [(e.color, e.pot, e.previous, e.keep) for e in pots.assign([0, 1, 2, 3, 0, 1], 3)] == [
        (0, 0, -1, False), (1, 1, -1, False), (2, 2, -1, False), (3, 2, 2, False)]
    plan = compile_plan(painting([0, 1, 2, 3, 0], n_pal=4),
                        Calibration(pots=[(110.0, 170.0, 5.0), (144.0, 170.0, 5.0), (178.0, 170.0, 5.0)]),
                        CompileOptions(order="plan"))
    prompts = [(u.color, u.pot) for u in plan.units if u.kind == "prompt"]
    assert prompts[:3] == [(0, 0), (1, 1), (2, 2)]
    assert len(prompts) == 4 and prompts[3][0] == 3 and prompts[3][1] != 0  # pot 0 is needed again


def test_unreachable_strokes_are_listed_before_anything_moves() -> None:
    far = Calibration().paper
    cal = Calibration(paper=type(far)(tl=(420.0, 100.0, 0.0), tr=(420.0, -100.0, 0.0),
                                      bl=(220.0, 100.0, 0.0)))
    with pytest.raises(UnreachableError, match=r"cannot reach \d+ strokes \(ids"):
        compile_plan(painting([0] * 10), cal)


def test_estimate_counts_time_and_material() -> None:
    e = estimate(compile_plan(painting([0, 0, 1, 1]), Calibration()))
    assert e.strokes == 4 and e.total_s > 10 and set(e.dips) == {0, 1} and e.paint_mm > 0


def test_passes_of_n_strokes_paint_the_plan_in_order_with_a_clean_between() -> None:
    p = painting([0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1], seed=3)
    plan = compile_plan(p, Calibration(), CompileOptions(pass_strokes=4))
    assert [sorted(plan.order[k : k + 4]) for k in (0, 4, 8)] == [[0, 1, 2, 3], [4, 5, 6, 7], [8, 9, 10, 11]]
    strokes_before = [sum(v.kind == "stroke" and v.end <= u.end for v in plan.units)
                      for u in plan.units if u.kind == "clean"]
    assert {4, 8, 12} <= set(strokes_before)  # a clean (and with a camera a photo) after each pass


def test_a_continued_plan_starts_from_the_pots_brush_and_tip_it_is_given() -> None:
    p = painting([0, 1, 2, 0, 1, 2, 3, 3], n_pal=4)
    tip = (150.0, -40.0, 60.0)
    # strokes 0-2 painted; pot 1 holds colour 0, pot 2 colour 1, colour 2 was mixed and set aside
    start = Start(painted=3, pots=(0, 1), mixed=(0, 1, 2), brush_mm=10.0, tip=tip)
    plan = compile_plan(p, Calibration(), CompileOptions(order="plan"), start)
    assert plan.order == [3, 4, 5, 6, 7] and plan.start == start
    asked = [plan.prompts[k] for k, u in enumerate(plan.units) if u.kind == "prompt"]
    assert [(q.kind, q.color) for q in asked] == [("restore", 2), ("mix", 3)]  # none mixed twice
    assert plan.ml.keys() == {0, 1, 2, 3}  # paint for the strokes still to paint only
    # the first move rises straight above where the tip is, not above the park position
    assert np.allclose(plan.steps[0].tip[:2], tip[:2], atol=0.5), plan.steps[0]
    assert not np.allclose(compile_plan(p, Calibration()).steps[0].tip[:2], tip[:2], atol=0.5)
