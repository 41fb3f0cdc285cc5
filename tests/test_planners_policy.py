from pathlib import Path

import pytest
import torch

from brushbot.core.brush import Brush
from brushbot.core.image_io import load_image, resize_to_width
from brushbot.objectives.losses import mse
from brushbot.planners.policy import PolicyPlanner

ROOT = Path(__file__).resolve().parents[1]
HAVE_L2 = (ROOT / "weights" / "policies" / "l2.pt").exists()
pytestmark = pytest.mark.skipif(not HAVE_L2, reason="bundled l2 policy missing")


def example(size: int = 64) -> torch.Tensor:
    img = resize_to_width(load_image(ROOT / "examples" / "astronaut.png"), size)
    return torch.from_numpy(img).permute(2, 0, 1)[None].float()


def test_more_samples_per_bundle_paint_closer_to_the_photo():
    """One of the ways each bundle is painted is the greedy one, so the first bundle is never
    worse; over a painting the best of four is better (each bundle's choice is myopic, so this
    is measured, not guaranteed)."""
    target = example()
    for n in (5, 100):
        one = PolicyPlanner.from_name("l2").plan(target, n, Brush())
        four = PolicyPlanner.from_name("l2", samples=4).plan(target, n, Brush())
        assert four.ctrl.shape == one.ctrl.shape == (1, n, 3, 2)
        if n == 5:
            assert float(mse(four.canvas, target)) <= float(mse(one.canvas, target)) + 1e-7
        else:
            assert float(mse(four.canvas, target)) < float(mse(one.canvas, target))


def test_the_seed_decides_the_painting():
    """A policy whose cell choice is random (structure placement: l1) paints by its seed; a refined
    one (l2) chooses greedily, so only when it paints each bundle several ways."""
    target = example()
    a = PolicyPlanner.from_name("l1", seed=1).plan(target, 20, Brush()).ctrl
    b = PolicyPlanner.from_name("l1", seed=1).plan(target, 20, Brush()).ctrl
    c = PolicyPlanner.from_name("l1", seed=2).plan(target, 20, Brush()).ctrl
    assert torch.equal(a, b) and not torch.equal(a, c)
    g1 = PolicyPlanner.from_name("l2", seed=1).plan(target, 20, Brush()).ctrl
    g2 = PolicyPlanner.from_name("l2", seed=2).plan(target, 20, Brush()).ctrl
    assert torch.equal(g1, g2)
    s1 = PolicyPlanner.from_name("l2", seed=1, samples=4).plan(target, 20, Brush()).ctrl
    s2 = PolicyPlanner.from_name("l2", seed=2, samples=4).plan(target, 20, Brush()).ctrl
    assert not torch.equal(s1, s2)


def test_the_plan_is_exactly_what_was_painted():
    """Asked for a count that no bundle size divides, past the point where bundles grow, the
    planner paints exactly that many strokes, and its canvas is its strokes rendered afresh."""
    from brushbot.render.raster import blank, composite

    target = example()
    plan = PolicyPlanner.from_name("l2").plan(target, 133, Brush())
    assert plan.ctrl.shape == (1, 133, 3, 2)
    again = composite(blank(1, 64, 64), plan.ctrl, plan.rgb, Brush())
    assert float((again - plan.canvas).abs().max()) < 1e-4


def test_a_painting_of_no_strokes_is_the_blank_canvas():
    plan = PolicyPlanner.from_name("l2").plan(example(), 0, Brush())
    assert plan.ctrl.shape == (1, 0, 3, 2) and plan.rgb.shape == (1, 0, 3)
    assert torch.equal(plan.canvas, torch.ones_like(plan.canvas))
