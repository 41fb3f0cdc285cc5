"""A reward is one entry in ``objectives.losses.REWARDS``: registering one is all painting with it takes."""

import numpy as np
import torch

from brushbot.objectives import losses
from brushbot.objectives.gains import clipped_l1_gains, painted_gains


def _pixels(seed: int, k: int = 3, m: int = 4, n: int = 50):
    g = torch.Generator().manual_seed(seed)
    o, y = torch.rand(3, k, n, generator=g), torch.rand(3, k, n, generator=g)
    wt, alpha = torch.rand(k, n, generator=g), torch.rand(k, m, n, generator=g)
    colour = torch.rand(k, m, 3, generator=g)
    return o, y, wt, alpha, colour


def test_the_fast_clipped_l1_gains_are_those_of_painting_every_stroke():
    for seed in range(5):
        args = _pixels(seed)
        fast = clipped_l1_gains(losses.L1_CLIP, *(a.clone() for a in args))
        assert torch.allclose(fast, painted_gains(losses.clipped_abs_error, *args), atol=1e-5)


def test_the_l2_gains_by_painting_every_stroke_are_the_weighted_squared_error_drop():
    o, y, wt, alpha, colour = _pixels(7, k=1, m=1)
    painted = o + alpha[0] * (colour[0, 0][:, None, None] - o)
    want = (((o - y) ** 2 - (painted - y) ** 2).sum(0) * wt).sum()
    assert torch.allclose(painted_gains(losses.squared_error, o, y, wt, alpha, colour)[0, 0], want, atol=1e-5)


def test_a_registered_reward_is_painted_for_by_the_greedy_and_search_planners(monkeypatch):
    """A toy reward (unclipped L1) added as one entry: both pixel planners accept it, score strokes
    by its own error (the plan differs from the clipped L1's) and lower its loss."""
    from brushbot.painter import PaintOptions, paint_image
    from brushbot.planners.registry import make_planner
    from brushbot.render.export import render_painting

    monkeypatch.setitem(losses.REWARDS, "abs", losses.Reward("abs", lambda c, y: (c - y).abs()))
    assert "abs" in losses.pixel_losses() and losses.scoring_loss("abs") == "abs"
    yy, xx = np.mgrid[0:48, 0:48] / 48.0
    image = np.stack([xx, yy, 0.5 * (xx + yy) ** 2], -1).astype(np.float32)
    opts = PaintOptions(strokes=12, tiles=1, size=48, colors=0)
    target = torch.from_numpy(image).permute(2, 0, 1)[None]
    for name, search in (("greedy", None), ("search", {"candidates": 24, "rounds": 1})):
        toy = paint_image(image, make_planner(name, reward="abs", search=search), opts)
        clipped = paint_image(image, make_planner(name, reward="l1", search=search), opts)
        assert not np.array_equal(toy.painting.ctrl, clipped.painting.ctrl), name
        canvas = torch.from_numpy(render_painting(toy.painting, 48).astype(np.float32) / 255).permute(2, 0, 1)[None]
        blank_loss = losses.image_loss("abs", torch.ones_like(target), target)
        assert float(losses.image_loss("abs", canvas, target)) < 0.7 * float(blank_loss), name


def test_a_registered_reward_is_a_training_reward(monkeypatch):
    """Training reads the same entry: the reward of a step is the drop in the toy's loss."""
    monkeypatch.setitem(losses.REWARDS, "abs", losses.Reward("abs", lambda c, y: (c - y).abs()))
    o, y, _, _, _ = _pixels(3)
    c0, c1, target = o[None], (0.5 * (o + y))[None], y[None]
    got = losses.Objective("abs").reward(c0, c1, target, None)
    assert torch.allclose(got, (c0 - target).abs().mean() - (c1 - target).abs().mean())
    assert float(got) > 0
