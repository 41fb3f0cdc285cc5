"""The trained painter's paint-time pieces: stroke decoding, cell choice, actor, observations,
rollout."""

import torch
from hypothesis import given
from hypothesis import strategies as st

from brushbot.agent.actor import Actor
from brushbot.agent.observation import EnvSpec, observe
from brushbot.agent.placement.structure import select_cells
from brushbot.core.brush import Brush
from brushbot.core.geometry import arc_length
from brushbot.planners.actions import decode, shorten
from brushbot.planners.bundles.rollout import rollout


def test_decoded_actions_are_strokes_a_brush_can_make():
    brush = Brush()
    a = torch.rand(500, 6, generator=torch.Generator().manual_seed(0))
    ctrl = decode(a, brush)
    assert ctrl.shape == (500, 3, 2)
    assert (arc_length(ctrl.numpy().astype("float64")) <= brush.max_length + 2e-3).all()
    assert (ctrl[:, 0] >= 0).all() and (ctrl[:, 0] <= 1).all()


def test_torch_shortening_matches_the_core_geometry():
    from brushbot.core.geometry import shorten as np_shorten

    ctrl = torch.tensor([[[0.0, 0.0], [1.5, 0.0], [0.0, 1.0]]], dtype=torch.float64)
    a = shorten(ctrl, 0.5).numpy()
    b = np_shorten(ctrl.numpy(), 0.5)
    assert abs(arc_length(a)[0] - 0.5) < 5e-3 and abs(arc_length(b)[0] - 0.5) < 1e-3


def test_cell_choice_is_distinct_and_follows_the_error():
    err = torch.zeros(2, 1, 64, 64)
    err[:, :, :16, :16] = 1.0  # only the top-left quarter is wrong
    cells = select_cells(err, 5, generator=torch.Generator().manual_seed(0))
    assert cells.shape == (2, 5)
    for row in cells:
        assert len(set(row.tolist())) == 5
    rows, cols = cells // 16, cells % 16
    assert (rows < 4).float().mean() > 0.5 and (cols < 4).float().mean() > 0.5


def test_cell_neighbourhoods_match_unfold():
    import torch.nn.functional as F

    from brushbot.agent.actor import neighbourhoods

    feat = torch.randn(3, 8, 16, 16)
    cells = torch.tensor([[0, 15, 240, 255, 17]] * 3)
    patches = F.unfold(F.pad(feat, (1, 1, 1, 1)), 3).view(3, -1, 256)
    ref = patches.gather(2, cells[:, None, :].expand(-1, patches.shape[1], -1)).transpose(1, 2)
    assert torch.equal(neighbourhoods(feat, cells), ref)


def test_cell_suppression_matches_a_plain_loop():
    """The cached neighbour table suppresses exactly the cells within SUPPRESS of each pick."""
    from brushbot.agent.placement.structure import SUPPRESS
    from brushbot.planners.cells import GRID

    err = torch.rand(3, 1, 64, 64)
    got = select_cells(err, 5, generator=torch.Generator().manual_seed(4))
    # reference: same Gumbel scores, neighbours masked cell by cell
    e = torch.nn.functional.avg_pool2d(err, 64 // GRID)[:, 0]
    u = torch.rand(e.shape, generator=torch.Generator().manual_seed(4)).clamp(1e-9, 1 - 1e-9)
    score = (2.0 * torch.log(e.clamp_min(1e-6)) - torch.log(-torch.log(u))).reshape(3, -1).tolist()
    for b in range(3):
        s = score[b]
        for i in range(5):
            best = max(range(GRID * GRID), key=lambda c: s[c])
            assert got[b, i].item() == best
            by, bx = divmod(best, GRID)
            for c in range(GRID * GRID):
                if abs(c // GRID - by) <= SUPPRESS and abs(c % GRID - bx) <= SUPPRESS:
                    s[c] = -1e9


def test_actor_features_are_its_modules_applied_in_order():
    """The actor's forward applies its layers as functions (fewer dispatches); it must compute what
    its ``local`` and ``context`` modules compute, so policy files keep their meaning."""
    torch.manual_seed(0)
    actor = Actor(in_ch=10).eval()
    x = torch.rand(2, 10, 64, 64)
    feat, ctx = actor._features(x)
    ref_feat = actor.local(x)
    assert torch.allclose(feat, ref_feat, atol=1e-6)
    assert torch.allclose(ctx, actor.context(ref_feat), atol=1e-6)


def test_refreshed_observation_equals_a_fresh_one():
    from brushbot.agent.observation import refresh, static_obs

    spec = EnvSpec(use_mask=True)
    y, m = torch.rand(2, 3, 128, 128), torch.rand(2, 1, 128, 128)
    st = static_obs(y, spec, m)
    obs = observe(torch.ones(2, 3, 128, 128), y, torch.zeros(2), spec, static=st)
    canvas = torch.rand(2, 3, 128, 128)
    fresh = observe(canvas, y, torch.full((2,), 7), spec, static=st)
    assert torch.equal(refresh(obs, canvas, 7, spec), fresh)


def test_finishing_sharpness_changes_only_the_second_half():
    torch.manual_seed(0)
    spec = EnvSpec(max_steps=4)
    actor = Actor(in_ch=spec.actor_channels, placement="structure")
    y = torch.rand(2, 3, 64, 64)
    plain, _, _ = rollout(actor, y, spec, reward="l2", seed=1)
    soft, _, _ = rollout(actor, y, spec, reward="l2", seed=1, finish=0.0)
    half = spec.max_steps // 2 * spec.strokes_per_step
    assert torch.equal(plain[:, :half], soft[:, :half])
    assert not torch.equal(plain[:, half:], soft[:, half:])
    assert actor.placement.finish_sharpness(False) is None and actor.placement.finish_sharpness(True) == 1.0
    assert Actor(placement="refined").placement.finish_sharpness(True) is None  # it has no cell choice


def _stripes(vertical: bool, size: int = 64) -> torch.Tensor:
    x = torch.zeros(1, 3, size, size)
    if vertical:
        x[..., ::8] = 1.0
    else:
        x[..., ::8, :] = 1.0
    return x


def test_structure_actor_follows_the_isophote_by_default():
    """With its turn at the neutral 0.5, a structure actor paints along the stripes of the target,
    whichever way they run, and the action stays the absolute 6-number one."""
    torch.manual_seed(0)
    actor = Actor(5, 8, 64, 9, placement="structure")
    with torch.no_grad():
        actor.head[-1].weight.zero_()
        actor.head[-1].bias.zero_()
    for vertical, along in ((True, 0.25), (False, 0.5)):
        obs = torch.rand(1, 9, 64, 64)
        obs[:, 3:6] = _stripes(vertical)
        with torch.no_grad():
            action = actor(obs)
        assert action.shape == (1, 5, 6)
        assert ((action >= 0) & (action <= 1)).all()
        assert torch.allclose(action[..., 2], torch.full((1, 5), along), atol=1e-4)


def test_structure_turn_is_learnable():
    torch.manual_seed(0)
    actor = Actor(5, 8, 64, 9, placement="structure")
    obs = torch.rand(2, 9, 64, 64)
    action = actor(obs)
    action[..., 2].sum().backward()
    assert actor.head[-1].weight.grad[2].abs().sum() > 0  # the turn's gradient reaches the head


def test_unknown_placement_is_refused():
    import pytest

    with pytest.raises(ValueError, match="placement"):
        Actor(placement="sideways")


def test_precomputed_isophote_turns_give_the_same_actions():
    """A rollout computes the target's isophote field once per painting; the actions must be
    those the actor computes from the observation itself."""
    from brushbot.agent.placement.structure import isophote_turns

    torch.manual_seed(0)
    actor = Actor(5, 8, 64, 9, placement="structure")
    obs = torch.rand(3, 9, 64, 64)
    with torch.no_grad():
        a = actor(obs, generator=torch.Generator().manual_seed(2))
        b, _, chosen = actor.act(obs, isophote_turns(obs[:, 3:6]), generator=torch.Generator().manual_seed(2))
    assert torch.equal(a, b) and chosen is None


@given(strokes=st.integers(0, 400), late=st.one_of(st.none(), st.integers(1, 40)),
       middle=st.one_of(st.none(), st.integers(1, 40)))
def test_bundle_sizes_paint_exactly_the_strokes_asked_for(strokes, late, middle):
    from brushbot.planners.bundles.rollout import LATE_FROM, MIDDLE_FROM, bundle_sizes

    spec = EnvSpec()
    sizes = bundle_sizes(strokes, spec, late, middle)
    assert sum(sizes) == strokes and all(s > 0 for s in sizes)
    horizon = spec.max_steps * spec.strokes_per_step
    done = 0
    for i, s in enumerate(sizes):
        wanted = spec.strokes_per_step
        if late is not None and done >= round(horizon * LATE_FROM):
            wanted = late
        elif middle is not None and done >= round(horizon * MIDDLE_FROM):
            wanted = middle
        assert s == wanted or (i == len(sizes) - 1 and s < wanted)
        done += s


def test_paint_bundles_are_the_placements_own_and_the_tiles_coarser():
    """The refined placement (greedy planner, l2 policy) paints in bundles of 5 and 10, the
    structure placement in 10 and 20, and any pass over a painted canvas (the tiles') in 10 and 20;
    a value given wins."""
    from brushbot.planners.bundles.rollout import LATE_BUNDLE, MIDDLE_BUNDLE, bundle_sizes, paint_settings

    spec = EnvSpec()
    refined, structure = (Actor(in_ch=spec.actor_channels, placement=p).placement for p in ("refined", "structure"))
    assert paint_settings(200, spec, refined)["sizes"] == bundle_sizes(200, spec, late=10, middle=5)
    assert paint_settings(200, spec, structure)["sizes"] == bundle_sizes(200, spec, late=20, middle=10)
    tiles = paint_settings(125, spec, refined, over_painted=True)["sizes"]
    assert tiles == bundle_sizes(125, spec, late=LATE_BUNDLE, middle=MIDDLE_BUNDLE) and len(tiles) < len(
        paint_settings(125, spec, refined)["sizes"])
    assert paint_settings(200, spec, refined, late=7, over_painted=True)["sizes"] == bundle_sizes(
        200, spec, late=7, middle=MIDDLE_BUNDLE)


def test_late_bundles_keep_the_strokes_before_them_and_the_trained_slots():
    """Bigger bundles late in the horizon leave the strokes before them as they were; a bundle of
    the trained size is painted exactly as without a schedule."""
    from brushbot.planners.bundles.rollout import bundle_sizes

    torch.manual_seed(0)
    spec = EnvSpec(max_steps=4)
    actor = Actor(in_ch=spec.actor_channels, placement="refined")
    torch.nn.init.normal_(actor.head[2].weight, std=0.1)  # a head that reads its inputs, slot included
    y = torch.rand(2, 3, 64, 64)
    plain, _, _ = rollout(actor, y, spec, reward="l2")
    same, _, _ = rollout(actor, y, spec, reward="l2", sizes=bundle_sizes(20, spec))
    assert torch.equal(plain, same)
    late, _, canvas = rollout(actor, y, spec, reward="l2", sizes=bundle_sizes(30, spec, late=10))
    assert late.shape[1] == 30
    assert torch.equal(late[:, :10], plain[:, :10]) and not torch.equal(late[:, 10:20], plain[:, 10:20])
