import pytest
import torch

from brushbot.core.brush import Brush
from brushbot.objectives.losses import mse, pixel_error
from brushbot.planners.scoring import patch_buckets
from brushbot.planners.search import SearchPlanner
from brushbot.render.raster import composite


def blob_target(size=48):
    t = torch.ones(1, 3, size, size)
    t[:, :, size // 4 : size // 2, size // 4 : 3 * size // 4] = torch.tensor([0.8, 0.2, 0.1]).view(1, 3, 1, 1)
    return t


def test_each_stroke_lowers_the_loss_and_respects_the_brush():
    brush = Brush()
    target = blob_target()
    planner = SearchPlanner(loss="l2", candidates=48, rounds=2, seed=1)
    plan = planner.plan(target, 6, brush)
    assert plan.ctrl.shape == (1, 6, 3, 2)
    before = mse(torch.ones_like(target), target).item()
    after = mse(plan.canvas, target).item()
    assert after < 0.5 * before
    from brushbot.core.geometry import arc_length

    assert (arc_length(plan.ctrl[0].numpy()) <= brush.max_length + 1e-3).all()


def test_batches_are_planned_together_and_the_seed_decides():
    target = torch.cat([blob_target(), 1 - blob_target()])
    a = SearchPlanner(candidates=32, rounds=1, seed=5).plan(target, 3, Brush())
    b = SearchPlanner(candidates=32, rounds=1, seed=5).plan(target, 3, Brush())
    assert a.ctrl.shape == (2, 3, 3, 2)
    assert torch.equal(a.ctrl, b.ctrl)


def test_content_mask_steers_the_strokes():
    target = torch.ones(1, 3, 48, 48) * 0.2
    mask = torch.zeros(1, 1, 48, 48)
    mask[..., :, 30:] = 1.0  # only the right part matters
    plan = SearchPlanner(loss="cm-l2", candidates=48, rounds=1).plan(target, 3, Brush(), masks=mask)
    xs = plan.ctrl[0, :, :, 0].mean(-1).numpy()
    assert (xs > 30 / 48 - 0.1).all()


@pytest.mark.parametrize("loss", ["l2", "l1"])
def test_candidate_scores_are_the_exact_loss_decrease(loss: str):
    """Scores come from patches sized per candidate; each must equal the loss drop of really
    painting that stroke (with the colour the scorer chose) over the whole canvas."""
    torch.manual_seed(1)
    target = torch.rand(2, 3, 96, 128)
    canvas = torch.rand(2, 3, 96, 128)
    planner = SearchPlanner(loss=loss)
    gen = torch.Generator().manual_seed(3)
    err = pixel_error(loss, canvas, target).sum(1).flatten(1)
    cand = planner._random(err, 40, Brush(), gen, 96 / 128)
    gain, col = planner._score(cand, canvas, target, None, Brush())
    before = pixel_error(loss, canvas, target).flatten(1).sum(1)
    for j in range(cand.shape[1]):
        after = composite(canvas, cand[:, j : j + 1], col[:, j : j + 1], Brush())
        drop = before - pixel_error(loss, after, target).flatten(1).sum(1)
        assert torch.allclose(gain[:, j], drop, rtol=1e-4, atol=1e-2)


def test_patch_buckets_end_with_the_full_patch():
    assert patch_buckets(74)[-1] == 74
    assert patch_buckets(74) == sorted(set(patch_buckets(74)))


@pytest.mark.parametrize("loss", ["l2", "cm-l2", "l1"])
def test_best_paint_is_the_paint_that_lowers_the_loss_most(loss):
    from brushbot.planners.scoring import best_paint

    g = torch.Generator().manual_seed(3)
    n, p = 7, 50
    alpha = torch.rand(n, 1, p, generator=g) * (torch.rand(n, 1, p, generator=g) > 0.3)
    old, goal = torch.rand(n, 3, p, generator=g), torch.rand(n, 3, p, generator=g)
    weight = torch.rand(n, p, generator=g) if loss.startswith("cm-") else None
    palette = torch.rand(6, 3, generator=g)
    gain, colour = best_paint(alpha, old, goal, weight, loss, palette)
    w = torch.ones(n, p) if weight is None else weight
    base = pixel_error(loss, old, goal)
    brute = torch.stack([((base - pixel_error(loss, old + (c[None, :, None] - old) * alpha, goal)).sum(1) * w).sum(-1)
                         for c in palette], 1)  # (n, K)
    assert torch.allclose(gain, brute.max(1).values, atol=1e-4)
    assert torch.equal(colour, palette[brute.argmax(1)])


def test_with_a_palette_every_stroke_is_planned_and_painted_in_one_of_its_paints():
    palette = torch.tensor([[0.8, 0.2, 0.1], [0.1, 0.1, 0.9], [0.5, 0.5, 0.5]])
    plan = SearchPlanner(loss="l2", candidates=32, rounds=1, seed=2).plan(blob_target(), 5, Brush(), palette=palette)
    assert all(any(torch.equal(c, p) for p in palette) for c in plan.rgb[0])
    assert (plan.rgb[0] == palette[0]).all(-1).any()  # the blob's red is used
    free = SearchPlanner(loss="l2", candidates=32, rounds=1, seed=2).plan(blob_target(), 5, Brush())
    assert not all(any(torch.equal(c, p) for p in palette) for c in free.rgb[0])
