from pathlib import Path

import pytest
import torch

from brushbot.core.brush import Brush
from brushbot.core.image_io import load_image, resize_to_width
from brushbot.objectives.losses import mse
from brushbot.planners.bundles import BundleSettings
from brushbot.planners.policy import PolicyPlanner

ROOT = Path(__file__).resolve().parents[1]
HAVE_L2 = (ROOT / "weights" / "policies" / "l2.pt").exists()
pytestmark = pytest.mark.skipif(not HAVE_L2, reason="bundled l2 policy missing")


def example(size: int = 64) -> torch.Tensor:
    img = resize_to_width(load_image(ROOT / "examples" / "astronaut.png"), size)
    return torch.from_numpy(img).permute(2, 0, 1)[None].float()


def test_more_samples_per_bundle_are_never_worse_for_the_first_bundle():
    """One of the ways each bundle is painted is the greedy one, so the first bundle is never
    worse than the greedy painting's, and the ways do differ. (Over a whole painting each
    bundle's choice is myopic: on 8 faces/val best-of-4 measured 2–5 % lower MSE, on this one
    example not always.)"""
    target = example()
    one = PolicyPlanner.from_name("l2").plan(target, 5, Brush())
    four = PolicyPlanner.from_name("l2", BundleSettings(samples=4)).plan(target, 5, Brush())
    assert four.ctrl.shape == one.ctrl.shape == (1, 5, 3, 2)
    assert float(mse(four.canvas, target)) <= float(mse(one.canvas, target)) + 1e-7
    longer = PolicyPlanner.from_name("l2", BundleSettings(samples=4)).plan(target, 60, Brush())
    assert not torch.equal(longer.ctrl, PolicyPlanner.from_name("l2").plan(target, 60, Brush()).ctrl)


def test_the_seed_decides_the_painting():
    """A policy whose cell choice is random (structure placement: gan) paints by its seed; l2's
    shortlist chooses greedily, so only when it paints each bundle several ways."""
    target = example()
    a = PolicyPlanner.from_name("gan", BundleSettings(seed=1)).plan(target, 20, Brush()).ctrl
    b = PolicyPlanner.from_name("gan", BundleSettings(seed=1)).plan(target, 20, Brush()).ctrl
    c = PolicyPlanner.from_name("gan", BundleSettings(seed=2)).plan(target, 20, Brush()).ctrl
    assert torch.equal(a, b) and not torch.equal(a, c)
    g1 = PolicyPlanner.from_name("l2", BundleSettings(seed=1)).plan(target, 20, Brush()).ctrl
    g2 = PolicyPlanner.from_name("l2", BundleSettings(seed=2)).plan(target, 20, Brush()).ctrl
    assert torch.equal(g1, g2)
    s1 = PolicyPlanner.from_name("l2", BundleSettings(seed=1, samples=4)).plan(target, 20, Brush()).ctrl
    s2 = PolicyPlanner.from_name("l2", BundleSettings(seed=2, samples=4)).plan(target, 20, Brush()).ctrl
    assert not torch.equal(s1, s2)


@pytest.mark.parametrize("policy", ["l2", "cm-l1"])
def test_the_plan_is_exactly_what_was_painted(policy):
    """Asked for a count that no bundle size divides, past the point where bundles grow, the
    planner paints exactly that many strokes, and its canvas is its strokes rendered afresh —
    also where the exact round's own coverage painted them (cm-l1's refined placement, l2's
    shortlist)."""
    from brushbot.render.raster import blank, composite

    target = example()
    plan = PolicyPlanner.from_name(policy).plan(target, 133, Brush())
    assert plan.ctrl.shape == (1, 133, 3, 2)
    again = composite(blank(1, 64, 64), plan.ctrl, plan.rgb, Brush())
    assert float((again - plan.canvas).abs().max()) < 1e-4


def test_a_painting_of_no_strokes_is_the_blank_canvas():
    plan = PolicyPlanner.from_name("l2").plan(example(), 0, Brush())
    assert plan.ctrl.shape == (1, 0, 3, 2) and plan.rgb.shape == (1, 0, 3)
    assert torch.equal(plan.canvas, torch.ones_like(plan.canvas))


@pytest.mark.parametrize("name", ["l2", "cm-l2", "l1"])
def test_a_distilled_policy_ranks_what_the_greedy_planner_leaves_to_its_map(name):
    """The bundled l2, cm-l2 and l1 are shortlist policies: their first quarter is the greedy planner's
    own picks under their reward (stroke for stroke; the planner without its blocking-in phase),
    and from there the trained ranker, not the
    map, chooses which proposals the exact round refines — with the ranker made neutral the
    strokes after 50 differ."""
    import copy

    from brushbot.agent.actor import neutral_actor
    from brushbot.agent.policy_file import LoadedPolicy
    from brushbot.perception.content_mask import content_masks
    from brushbot.planners.greedy.block_in import BlockIn
    from brushbot.planners.greedy.planner import GreedyPlanner

    target = example()
    masks = content_masks(target) if name.startswith("cm-") else None
    learned = PolicyPlanner.from_name(name)
    assert learned.policy.actor.placement.name == "shortlist" and learned.policy.reward == name
    plan = learned.plan(target, 80, Brush(), masks=masks)
    own_map = learned.policy.actor.placement.propose.grid
    greedy = GreedyPlanner(name, grid=own_map, blocking=BlockIn(strokes=0)).plan(target, 80, Brush(), masks=masks)
    assert torch.allclose(plan.ctrl[:, :50], greedy.ctrl[:, :50], atol=1e-6)
    pol = learned.policy
    neutral = PolicyPlanner(LoadedPolicy(neutral_actor(pol.actor), pol.spec, pol.reward, copy.deepcopy(pol.meta)), name)
    other = neutral.plan(target, 80, Brush(), masks=masks)
    assert torch.allclose(other.ctrl[:, :50], plan.ctrl[:, :50], atol=1e-6)
    assert not torch.allclose(other.ctrl[:, 50:], plan.ctrl[:, 50:], atol=1e-3)
