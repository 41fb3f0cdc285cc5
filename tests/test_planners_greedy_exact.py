"""Exact gains of straight strokes (planners/greedy/exact.py) against the renderer, and the fine round
that uses them."""

import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from brushbot.core.brush import Brush
from brushbot.planners.greedy.exact import straight_gains
from brushbot.render.fitted import composite_fitted
from brushbot.render.straight import scan_pixels

SIZE = 64


def _variants(seed: int, k: int, m: int, spread: float) -> tuple[torch.Tensor, torch.Tensor]:
    """``k`` picks of ``m`` nearby straight strokes each, in pixels, on the canvas (some at its
    border, some steep, some a dab), none longer than the brush's limit (half the canvas; the
    compositor's patch holds no longer one) for a ``spread`` up to 0.08."""
    g = torch.Generator().manual_seed(seed)
    mid = torch.rand(1, k, 1, 2, generator=g) * 1.2 - 0.1
    theta = torch.rand(1, k, 1, 1, generator=g) * 6.3
    half = torch.rand(1, k, 1, 1, generator=g) * 0.175 + 0.005  # 2·0.18 + 2·√2·0.04 < 0.5
    unit = torch.cat([theta.cos(), theta.sin()], -1)
    jitter = (torch.rand(1, k, m, 2, 2, generator=g) - 0.5) * spread
    start = (mid - half * unit + jitter[..., 0, :]).clamp(0.0, 1.0) * SIZE
    end = (mid + half * unit + jitter[..., 1, :]).clamp(0.0, 1.0) * SIZE
    return start, end


def _coverage_everywhere(start: torch.Tensor, end: torch.Tensor, radius: float) -> torch.Tensor:
    """The renderer's coverage ``(B, k, m, SIZE²)`` of each stroke, over the whole canvas."""
    ctrl = torch.stack([start, (start + end) / 2, end], -2).reshape(-1, 3, 2)
    from brushbot.render.raster import alpha_patches, patch_index

    alpha, origin = alpha_patches(ctrl, radius, SIZE, SIZE, SIZE)
    full = torch.zeros(ctrl.shape[0], SIZE * SIZE)
    full.scatter_(1, patch_index(origin, *alpha.shape[-2:], SIZE), alpha.flatten(1))
    return full.view(*start.shape[:3], SIZE * SIZE)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 6), st.integers(1, 9), st.floats(0.0, 0.1))
def test_the_pixels_read_hold_every_pixel_any_variant_covers_once(seed, k, m, spread):
    start, end = _variants(seed, k, m, spread)
    radius = Brush().radius * SIZE
    flat, px, py = scan_pixels(start, end, radius, SIZE, SIZE)
    covered = _coverage_everywhere(start, end, radius).amax(2) > 0  # (1, k, SIZE²)
    on = px[:, :, 0] > 0
    for i in range(k):
        read = flat[0, i][on[0, i]]
        assert read.unique().numel() == read.numel()  # no pixel twice
        assert set(covered[0, i].nonzero()[:, 0].tolist()) <= set(read.tolist())
        ij = torch.stack([read % SIZE, read // SIZE], -1).float() + 0.5  # the centres given are these pixels'
        assert torch.equal(ij, torch.stack([px[0, i, 0][on[0, i]], py[0, i, 0][on[0, i]]], -1))


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 4), st.integers(1, 5), st.sampled_from(["l2", "cm-l1"]))
def test_exact_gains_are_those_of_the_stroke_painted_alone(seed, k, m, loss):
    """Each stroke painted by the compositor on its own, in its fitted colour: the drop in the
    weighted per-pixel error (squared from its sums, or L1* pixel by pixel) is what
    ``straight_gains`` says, to float precision."""
    from brushbot.objectives.losses import pixel_error

    torch.manual_seed(seed)
    canvas, target, weight = torch.rand(2, 3, SIZE, SIZE), torch.rand(2, 3, SIZE, SIZE), torch.rand(2, 1, SIZE, SIZE)
    start, end = _variants(seed, k, m, 0.08)
    start, end = torch.cat([start, start.flip(1)]), torch.cat([end, end.flip(1)])  # a batch of 2
    brush = Brush()
    got = straight_gains(canvas, target, weight, start, end, brush.radius * SIZE, loss=loss)
    for i in range(k):
        for j in range(m):
            a, e = start[:, i, j] / SIZE, end[:, i, j] / SIZE
            painted, _ = composite_fitted(canvas, torch.stack([a, (a + e) / 2, e], 1)[:, None], target, brush)
            drop = pixel_error(loss, canvas, target) - pixel_error(loss, painted, target)
            want = (weight * drop).sum((1, 2, 3))
            assert torch.allclose(got[:, i, j], want, rtol=1e-4, atol=1e-3)



@settings(max_examples=10, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 4), st.integers(1, 5), st.sampled_from(["l2", "cm-l1"]))
def test_with_a_palette_each_stroke_is_scored_in_the_paint_nearest_its_fitted_colour(seed, k, m, loss):
    """Scored as it will be painted: the colour kept is a paint (the one nearest the fitted
    colour) and the gain is that of painting the stroke in it."""
    from brushbot.objectives.losses import pixel_error
    from brushbot.render.straight import paint_pixels

    torch.manual_seed(seed)
    canvas, target, weight = torch.rand(1, 3, SIZE, SIZE), torch.rand(1, 3, SIZE, SIZE), torch.rand(1, 1, SIZE, SIZE)
    palette = torch.rand(5, 3)
    start, end = _variants(seed, k, m, 0.08)
    radius = Brush().radius * SIZE
    fitted = straight_gains(canvas, target, weight, start, end, radius, loss=loss, keep=True)[1]
    got, scored = straight_gains(canvas, target, weight, start, end, radius, loss=loss, keep=True, palette=palette)
    for j in range(m):
        choice = torch.full((1, k), j)
        pixel, alpha, colour = scored.chosen(choice)
        nearest = palette[(fitted.chosen(choice)[2][..., None, :] - palette).pow(2).sum(-1).argmin(-1)]
        assert torch.equal(colour, nearest)
        for i in range(k):
            painted = paint_pixels(canvas, pixel[:, i:i + 1], alpha[:, i:i + 1], colour[:, i:i + 1])
            want = (weight * (pixel_error(loss, canvas, target) - pixel_error(loss, painted, target))).sum()
            assert torch.allclose(got[0, i, j], want, rtol=1e-4, atol=1e-3)

def test_the_exact_fine_round_never_keeps_a_worse_stroke_than_the_closed_form_one():
    """The exact round chooses among the closed form's best-rated variants, its own choice among
    them, so each pick's stroke gains, exactly, at least as much; on this target most gain more."""
    from brushbot.agent.observation import EnvSpec, observe
    from brushbot.planners.actions import chord_on_paper
    from brushbot.planners.greedy.proposals.gain_map import GainMap
    from brushbot.planners.greedy.proposals.lines import unit_vectors
    from brushbot.planners.greedy.proposals.painting import TargetFeatures
    from brushbot.planners.greedy.proposals.selection import select_proposals
    from brushbot.render.raster import blank

    torch.manual_seed(3)
    yy, xx = torch.meshgrid(*(2 * [torch.linspace(0, 1, 128)]), indexing="ij")
    y = torch.stack([0.5 + 0.4 * torch.sin(9 * xx + 4 * yy), 0.5 + 0.4 * torch.cos(7 * yy), 0.4 + 0.3 * xx])[None]
    canvas = blank(1, 128, 128)
    obs = observe(canvas, y, torch.zeros(1), EnvSpec())
    fine = GainMap(16, 0.5)
    painting = TargetFeatures(y, None, 64, "l2")
    gains = {}
    with torch.no_grad():
        phi = fine.pixel_features(obs, painting.at(canvas, False))
        cells, bins = select_proposals(fine.rate(phi), 8)
        for exact in (False, True):
            mid, turn, length, chosen = fine.refine(phi, cells, bins, painting.at(canvas, exact))
            assert (chosen is not None) == exact
            unit = unit_vectors(turn)
            start, chord = chord_on_paper(mid.clamp(0, 1), unit, length * 0.25)
            ends = (start * 128)[:, :, None], (torch.addcmul(start, chord, unit) * 128)[:, :, None]
            gains[exact] = straight_gains(canvas, y, torch.ones(1, 1, 128, 128), *ends, Brush().radius * 128)[..., 0]
    assert (gains[True] >= gains[False] - 1e-3).all()
    assert (gains[True] > gains[False] + 1e-3).sum() >= 4


def test_picks_scored_in_groups_of_similar_length_score_alike(monkeypatch):
    """A batch of many picks is scored in groups, each over the pixels its longest pick needs;
    the gains are those of scoring all picks together."""
    import brushbot.planners.greedy.exact as exact

    torch.manual_seed(5)
    canvas, target, weight = torch.rand(3, 3, SIZE, SIZE), torch.rand(3, 3, SIZE, SIZE), torch.rand(3, 1, SIZE, SIZE)
    picks = [_variants(seed, 24, 4, 0.05) for seed in range(3)]
    start, end = torch.cat([p[0] for p in picks]), torch.cat([p[1] for p in picks])
    radius = Brush().radius * SIZE
    grouped = straight_gains(canvas, target, weight, start, end, radius)
    monkeypatch.setattr(exact, "GROUPS", 1)
    together = straight_gains(canvas, target, weight, start, end, radius)
    assert torch.allclose(grouped, together, rtol=1e-4, atol=1e-3)
    assert grouped.shape == (3, 24, 4) and not torch.equal(grouped[0], grouped[1])


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 8), st.integers(1, 4), st.booleans())
def test_strokes_painted_from_their_scores_are_those_the_compositor_paints(seed, k, m, grouped):
    """One stroke of each pick painted from what scoring measured (its pixels, coverage and colour;
    `paint_pixels`) gives the canvas the compositor paints from the strokes' control points, in
    order (crowded picks share pixels), in scored groups or not."""
    import brushbot.planners.greedy.exact as exact
    from brushbot.render.straight import paint_pixels

    torch.manual_seed(seed)
    canvas, target, weight = torch.rand(2, 3, SIZE, SIZE), torch.rand(2, 3, SIZE, SIZE), torch.ones(2, 1, SIZE, SIZE)
    start, end = _variants(seed, k, m, 0.08)
    start, end = torch.cat([start, start.flip(1)]), torch.cat([end, end.flip(1)])
    choice = torch.randint(0, m, (2, k))
    old = exact.GROUP_PICKS, exact.GROUPS
    exact.GROUP_PICKS, exact.GROUPS = (2, 3) if grouped else old
    try:
        _, scored = straight_gains(canvas, target, weight, start, end, Brush().radius * SIZE, keep=True)
    finally:
        exact.GROUP_PICKS, exact.GROUPS = old
    pick = choice[..., None, None].expand(2, k, 1, 2)
    a, e = start.gather(2, pick)[:, :, 0] / SIZE, end.gather(2, pick)[:, :, 0] / SIZE
    want, want_rgb = composite_fitted(canvas, torch.stack([a, (a + e) / 2, e], 2), target, Brush())
    pixel, alpha, colour = scored.chosen(choice)
    assert torch.allclose(colour, want_rgb, atol=1e-5)
    assert torch.allclose(paint_pixels(canvas, pixel, alpha, colour), want, atol=1e-5)


def test_a_neutral_head_returns_the_exact_rounds_strokes_as_it_would_compute_them():
    """At paint time a neutral head's strokes are the exact round's choice: the actor returns
    them as actions at once, which decode to the control points the rollout paints, and to what
    the head's own arithmetic gives (within float rounding)."""
    from brushbot.agent.actor import Actor
    from brushbot.agent.observation import EnvSpec, observe
    from brushbot.planners.actions import decode
    from brushbot.planners.greedy.proposals.painting import TargetFeatures

    torch.manual_seed(2)
    spec = EnvSpec()
    actor = Actor(in_ch=spec.actor_channels, placement="refined").eval()
    y = torch.rand(1, 3, 128, 128)
    canvas = torch.ones_like(y)
    obs = observe(canvas, y, torch.zeros(1), spec)
    view = TargetFeatures(y, None, spec.obs_size, "l2").at(canvas, True)
    with torch.no_grad():
        fast, _, chosen = actor.act(obs, view)
        assert chosen is not None
        assert torch.allclose(decode(fast, spec.brush), chosen.ctrl(), atol=1e-5)
        picks = actor.placement.pick(obs, 5, view, generator=None, sharpness=None, explore=0.0, neutral=True)
        slow = actor.placement.place(torch.full((1, 5, 6), 0.5), picks, obs)  # the head's arithmetic, same choice
        assert torch.allclose(fast, slow, atol=1e-5)
        torch.nn.init.normal_(actor.head[2].weight, std=0.1)  # a head that moves its strokes: none chosen
        assert actor.act(obs, view)[2] is None


def test_the_exact_round_scores_by_the_loss_the_reward_names(monkeypatch):
    """Which per-pixel loss the exact round ranks strokes by comes from the reward's entry in the
    registry: cm-l1 by its own (clipped L1 × mask); scoring it by weighted L2 paints other strokes."""
    from dataclasses import replace

    from brushbot.agent.actor import Actor
    from brushbot.agent.observation import EnvSpec
    from brushbot.objectives import losses
    from brushbot.planners.bundles.rollout import rollout

    assert losses.scoring_loss("cm-l1") == "cm-l1" and losses.scoring_loss("l2") == "l2"
    torch.manual_seed(4)
    spec = EnvSpec(use_mask=True, max_steps=3)
    actor = Actor(in_ch=spec.actor_channels, placement="refined")
    y, mask = torch.rand(1, 3, 128, 128), torch.rand(1, 1, 128, 128)
    l1, _, _ = rollout(actor, y, spec, reward="cm-l1", masks=mask, exact_from=0)
    monkeypatch.setitem(losses.REWARDS, "cm-l1", replace(losses.REWARDS["cm-l1"], scored_by="cm-l2"))
    l2, _, _ = rollout(actor, y, spec, reward="cm-l1", masks=mask, exact_from=0)
    assert not torch.equal(l1, l2)
