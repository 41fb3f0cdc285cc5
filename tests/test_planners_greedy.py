"""The greedy planner (no network) and the one planner factory."""

from pathlib import Path

import pytest
import torch

from brushbot.core.brush import Brush
from brushbot.core.errors import InputError
from brushbot.core.image_io import load_image, resize_to_width
from brushbot.objectives.losses import mse
from brushbot.planners.bundles import BundleSettings
from brushbot.planners.cells import GRID
from brushbot.planners.greedy.block_in import BlockIn
from brushbot.planners.greedy.painter import GREEDY_GRID
from brushbot.planners.greedy.planner import GreedyPlanner
from brushbot.planners.greedy.refined import RefinedPlacement
from brushbot.planners.registry import make_planner

ROOT = Path(__file__).resolve().parents[1]


def example(size: int = 64) -> torch.Tensor:
    img = resize_to_width(load_image(ROOT / "examples" / "astronaut.png"), size)
    return torch.from_numpy(img).permute(2, 0, 1)[None].float()


def test_greedy_paints_closer_with_every_bundle_and_with_the_exact_round():
    target = example()
    mask = torch.rand(1, 1, 64, 64, generator=torch.Generator().manual_seed(0))
    planner = GreedyPlanner("cm-l1")
    assert planner.uses_mask and planner.name == "greedy"
    few = planner.plan(target, 20, Brush(), masks=mask)
    many = planner.plan(target, 120, Brush(), masks=mask)
    assert many.ctrl.shape == (1, 120, 3, 2)
    assert float(mse(many.canvas, target)) < 0.5 * float(mse(few.canvas, target))
    rough = GreedyPlanner("cm-l1", BundleSettings(exact=False)).plan(target, 120, Brush(), masks=mask)
    assert not torch.equal(rough.ctrl, many.ctrl)


@pytest.mark.skipif(not (ROOT / "weights" / "policies" / "cm-l1.pt").exists(), reason="bundled cm-l1 missing")
def test_greedy_cm_l1_on_the_policies_grid_paints_what_the_bundled_cm_l1_file_paints():
    """The bundled cm-l1 file's network is neutral (its head's output layer is zero): it paints
    exactly the greedy planner's strokes on the policies' 16² map (without the greedy planner's
    blocking-in phase), which need no network; the default greedy planner's denser map paints others."""
    target = example()
    mask = torch.rand(1, 1, 64, 64, generator=torch.Generator().manual_seed(1))
    policy = make_planner("policy", policy="cm-l1")
    assert not policy.policy.actor.head_acts()
    a = policy.plan(target, 80, Brush(), masks=mask)
    b = GreedyPlanner("cm-l1", grid=GRID, blocking=BlockIn(strokes=0)).plan(target, 80, Brush(), masks=mask)
    assert torch.equal(a.ctrl, b.ctrl) and torch.equal(a.rgb, b.rgb)
    dense = make_planner("greedy").plan(target, 80, Brush(), masks=mask)
    assert dense.ctrl.shape == a.ctrl.shape and not torch.allclose(dense.ctrl, a.ctrl, atol=1e-3)


def test_the_greedy_planners_denser_map_paints_closer_than_the_policies_grid():
    target = example()
    dense = GreedyPlanner("l2").plan(target, 150, Brush())
    sparse = GreedyPlanner("l2", grid=GRID).plan(target, 150, Brush())
    assert GreedyPlanner("l2").grid > GRID
    assert float(mse(dense.canvas, target)) < 0.95 * float(mse(sparse.canvas, target))


@pytest.mark.parametrize("name", ["greedy", "search"])
def test_a_pixel_planner_asked_for_gan_says_it_cannot(name):
    with pytest.raises(InputError, match="gan"):
        make_planner(name, reward="gan")


def test_the_factory_refuses_unknown_planners_and_a_reward_for_a_policy():
    with pytest.raises(InputError, match="unknown planner"):
        make_planner("dream")
    with pytest.raises(InputError, match="reward"):
        make_planner("policy", reward="l2")
    assert make_planner("search", search={"candidates": 8}, seed=3).candidates == 8
    assert make_planner("greedy", seed=4, bundles=BundleSettings(samples=2)).settings == BundleSettings(2, 4)


@pytest.mark.parametrize("planner", ["greedy", "search"])
def test_a_zero_mask_region_still_gets_painted(planner):
    """The mask orders the work, it does not cut the canvas: where the content mask is 0 the
    paint-time weight is MASK_FLOOR, so a dark background there is painted over, not left white."""
    target = example().clone()
    target[..., :32] = 0.1
    mask = torch.zeros(1, 1, 64, 64)
    mask[..., :, 32:] = 1.0
    search = {"candidates": 48, "rounds": 1} if planner == "search" else None
    plan = make_planner(planner, reward="cm-l1", search=search).plan(target, 200, Brush(), masks=mask)
    left = (plan.canvas - target)[..., :32].pow(2).mean()
    assert float(left) < 0.5 * (1.0 - 0.1) ** 2  # white paper there would be 0.81


def test_with_a_palette_every_stroke_is_painted_in_one_of_its_paints():
    """Planned in the paints: the strokes' colours are palette colours, and the planner's own
    canvas is the one those colours paint (later strokes answered it)."""
    from brushbot.evaluate.replay import paint_in_place
    from brushbot.render.raster import blank

    target = example()
    palette = torch.tensor([[0.9, 0.8, 0.7], [0.2, 0.2, 0.3], [0.8, 0.3, 0.2], [0.4, 0.5, 0.8]])
    plan = make_planner("greedy", reward="l2").plan(target, 30, Brush(), palette=palette)
    dist = (plan.rgb.reshape(-1, 1, 3) - palette[None]).abs().amax(-1).min(1).values
    assert float(dist.max()) < 1e-6
    replay = paint_in_place(blank(1, 64, 64).contiguous(), plan.ctrl, plan.rgb, Brush())
    assert float((replay - plan.canvas).abs().mean()) < 0.01


def test_the_headroom_benchmarks_oracle_variants_paint_with_the_greedy_planner():
    """``benchmarks/greedy_headroom.py``: the variants that hand the greedy planner an oracle's
    picks must run the greedy planner with their own placement (a public parameter, nothing
    patched), not the search planner their names start with."""
    import importlib.util

    from brushbot.planners.search import SearchPlanner

    path = ROOT / "benchmarks" / "greedy_headroom.py"
    spec = importlib.util.spec_from_file_location("greedy_headroom", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    for name in ("greedy", "search-picks", "refined-map", "exact-81", "one-stroke"):
        assert isinstance(bench.planner(name, "l2"), GreedyPlanner), name
    assert bench.planner("greedy", "l2").placement is RefinedPlacement
    for name in bench.PLACEMENTS:
        placement = bench.planner(name, "l2").placement
        assert issubclass(placement, RefinedPlacement) and placement is not RefinedPlacement, name
        placement(16, 0.5).eval()  # a working module (a rollout sets it to eval)
    oracles = {"search-picks", "refined-map", "refined-top64", "exact-81", "exact-map", "mutations"}
    assert oracles <= bench.PLACEMENTS.keys()
    assert bench.planner("exact-81", "l2").placement(16, 0.5).propose.exact_candidates == 81
    assert bench.planner("refined-top64", "l2").placement.top == 64
    assert isinstance(bench.planner("search", "cm-l1"), SearchPlanner)
    assert isinstance(bench.planner("search-straight", "l2"), SearchPlanner)
    assert bench.planner("refined-map", "cm-l1").reward == "cm-l1"  # --reward reaches the greedy variants
    assert bench.planner("refined-map", "l2").grid == GREEDY_GRID  # the greedy planner's own map by default
    assert bench.planner("one-stroke", "l2", 16).grid == 16  # --grid reaches the greedy variants


def test_the_greedy_planner_paints_with_the_placement_it_is_given():
    """``GreedyPlanner.placement``: a subclass of the refined placement is what picks the strokes."""
    picked = []

    class Counting(RefinedPlacement):
        def pick(self, obs, k, view, **kwargs):
            picked.append(k)
            return super().pick(obs, k, view, **kwargs)

    target = example(32)
    own = GreedyPlanner("l2").plan(target, 10, Brush())
    counted = GreedyPlanner("l2", placement=Counting).plan(target, 10, Brush())
    assert sum(picked) == 10 and torch.equal(own.ctrl, counted.ctrl)


def test_the_exact_round_scores_as_many_variants_as_the_gain_map_is_told():
    from brushbot.planners.greedy.proposals.gain_map import GainMap
    from brushbot.planners.greedy.proposals.local_rounds import EXACT_CANDIDATES

    sizes = {}

    class Recording(GainMap):
        def exact_best(self, cand, view):
            sizes[self.exact_candidates] = cand.shape[2]
            return super().exact_best(cand, view)

    for n in (EXACT_CANDIDATES, 27):
        class Placement(RefinedPlacement):
            def __init__(self, grid, max_length, brush_width=0.05, n=n):
                super().__init__(grid, max_length, brush_width)
                self.propose = Recording(grid, max_length, brush_width, exact_candidates=n)

        GreedyPlanner("l2", placement=Placement).plan(example(32), 10, Brush())
    assert sizes == {EXACT_CANDIDATES: EXACT_CANDIDATES, 27: 27}
