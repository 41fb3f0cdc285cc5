"""The greedy planner's blocking-in phase: its first strokes on white paper go where the mask is."""

from dataclasses import replace

import torch

from brushbot.core.brush import Brush
from brushbot.planners.bundles import BundleSettings, plan_bundles
from brushbot.planners.greedy.block_in import BlockIn
from brushbot.planners.greedy.painter import GreedyPainter, greedy_spec
from brushbot.planners.greedy.planner import GreedyPlanner


def two_halves() -> tuple[torch.Tensor, torch.Tensor]:
    """A target with as much to paint on the right as on the left; a mask that lights the left."""
    g = torch.Generator().manual_seed(0)
    target = torch.rand(1, 3, 8, 8, generator=g).repeat_interleave(8, 2).repeat_interleave(8, 3)
    mask = torch.zeros(1, 1, 64, 64)
    mask[..., :, :28] = 1.0
    mask[..., :, 28:36] = 0.4
    return target, mask


def left_share(ctrl: torch.Tensor) -> float:
    return float((ctrl[0, :, :, 0].mean(-1) < 0.5).float().mean())


def test_the_phase_is_at_most_its_share_of_a_pass():
    b = BlockIn(strokes=100, share=0.5)
    assert [b.count(n) for n in (0, 1, 60, 200, 1000)] == [0, 0, 30, 100, 100]
    assert BlockIn(strokes=0).count(200) == 0
    m = torch.tensor([0.0, 0.5, 1.0, 1.5])
    assert torch.allclose(b.weights(m), torch.tensor([0.0, 0.5, 1.0, 1.0]) ** b.gamma)


def test_blocked_in_strokes_go_where_the_mask_is_and_the_rest_fill_the_canvas():
    target, mask = two_halves()
    on = GreedyPlanner("cm-l1").plan(target, 60, Brush(), masks=mask)
    off = GreedyPlanner("cm-l1", blocking=BlockIn(strokes=0)).plan(target, 60, Brush(), masks=mask)
    assert on.ctrl.shape == off.ctrl.shape == (1, 60, 3, 2)
    first = GreedyPlanner().blocking.count(60)
    assert left_share(on.ctrl[:, :first]) > 0.9
    assert left_share(on.ctrl[:, :first]) > left_share(off.ctrl[:, :first]) + 0.1
    assert left_share(on.ctrl[:, first:]) < 0.8  # later strokes paint the right half too


def test_the_phase_is_the_bundles_planned_for_the_sharper_mask_with_no_floor():
    target, mask = two_halves()
    planner = GreedyPlanner("cm-l1")
    plan = planner.plan(target, 40, Brush(), masks=mask)
    spec = greedy_spec(Brush(), True)
    n = planner.blocking.count(40)
    b = planner.blocking
    first = plan_bundles(GreedyPainter(spec.strokes_per_step, Brush(), planner.grid), spec, "cm-l1",
                         BundleSettings(mask_floor=0.0, middle_bundle=b.middle_bundle), target, n, masks=mask**b.gamma)
    assert torch.equal(plan.ctrl[:, :n], first.ctrl)
    floored = plan_bundles(GreedyPainter(spec.strokes_per_step, Brush(), planner.grid), spec, "cm-l1",
                           BundleSettings(middle_bundle=b.middle_bundle), target, n, masks=mask**b.gamma)
    assert not torch.equal(floored.ctrl, first.ctrl)


def test_over_a_painted_canvas_and_without_a_mask_nothing_is_blocked_in():
    target, mask = two_halves()
    start = torch.full_like(target, 0.5)
    off = replace(GreedyPlanner("cm-l1"), blocking=BlockIn(strokes=0))
    a = GreedyPlanner("cm-l1").plan(target, 30, Brush(), masks=mask, canvas=start)
    b = off.plan(target, 30, Brush(), masks=mask, canvas=start)
    assert torch.equal(a.ctrl, b.ctrl)
    c = GreedyPlanner("l2").plan(target, 30, Brush())
    d = GreedyPlanner("l2", blocking=BlockIn(strokes=0)).plan(target, 30, Brush())
    assert torch.equal(c.ctrl, d.ctrl)


def test_progress_runs_once_over_the_whole_pass():
    target, mask = two_halves()
    seen: list[tuple[int, int]] = []
    GreedyPlanner("cm-l1").plan(target, 40, Brush(), masks=mask, progress=lambda i, n: seen.append((i, n)))
    assert {n for _, n in seen} == {40}
    done = [i for i, _ in seen]
    assert done == sorted(done) and done[-1] == 40
