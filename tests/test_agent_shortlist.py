"""The shortlist placement and its ranker: what the ranker decides, and what it leaves to the map."""

import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from brushbot.agent.actor import Actor
from brushbot.agent.observation import EnvSpec, observe
from brushbot.agent.placement import shortlist
from brushbot.agent.placement.shortlist import MAP_UNTIL, ShortlistPlacement, proposal_table
from brushbot.agent.policy_file import load_policy, save_policy
from brushbot.agent.ranker import Ranker
from brushbot.core.brush import Brush
from brushbot.planners.bundles.rollout import paint_settings, rollout
from brushbot.planners.greedy.proposals.bins import ANGLES, LENGTHS
from brushbot.planners.greedy.proposals.painting import TargetFeatures
from brushbot.planners.greedy.refined import RefinedPlacement

SPEC = EnvSpec(max_steps=40)


def _state(seed: int, step: int, size: int = 64):
    """A target, a half-painted canvas, the observation at ``step`` and the painting's view."""
    g = torch.Generator().manual_seed(seed)
    target = torch.nn.functional.interpolate(torch.rand(1, 3, 6, 6, generator=g), size=size, mode="bilinear")
    canvas = torch.ones(1, 3, size, size)
    canvas[..., : size // 2, :] = target[..., : size // 2, :]
    obs = observe(canvas, target, torch.tensor([step]), SPEC)
    view = TargetFeatures(target, None, SPEC.obs_size, "l2").at(canvas, True)
    return obs, view


def _picks(placement, obs, view, k=3):
    return placement.pick(obs, k, view, generator=None, sharpness=None, explore=0.0, neutral=True)


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 10_000))
def test_a_neutral_ranker_ranks_proposals_as_the_map_does(seed):
    """An untrained ranker's residual is zero: its scores are an increasing function of the map's
    ratings, so it shortlists the map's own best (the ablation's neutral ranker)."""
    torch.manual_seed(seed)
    ranker = Ranker()
    assert ranker.neutral()
    gains = torch.randn(2, ANGLES * len(LENGTHS), 16, 16)
    scores = ranker(torch.rand(2, 9, 64, 64), gains)
    top = gains.flatten(1).amax(1)
    assert torch.equal(scores.flatten(1).topk(20, 1).indices, gains.flatten(1).topk(20, 1).indices)
    assert torch.allclose(scores.flatten(1).amax(1), torch.full_like(top, 10.0))


def test_the_proposal_table_holds_each_directions_best_length():
    gains = torch.randn(1, ANGLES * len(LENGTHS), 16, 16)
    bins, cells = proposal_table(gains)
    assert bins.shape == cells.shape == (1, ANGLES * 256)
    rated = gains.flatten(2)[0, bins[0], cells[0]]
    best = gains.view(1, ANGLES, len(LENGTHS), 256).amax(2).reshape(-1)
    assert torch.equal(rated, best)


def test_before_its_start_the_shortlist_paints_the_maps_picks():
    """Early in a painting the map picks, as the refined placement does."""
    obs, view = _state(0, step=int(SPEC.max_steps * MAP_UNTIL) - 1)
    placement, refined = ShortlistPlacement(16, 0.5), RefinedPlacement(16, 0.5)
    torch.nn.init.normal_(placement.ranker.mix[-1].weight)  # a ranker that would choose otherwise
    mine, theirs = _picks(placement, obs, view), _picks(refined, obs, view)
    assert torch.equal(mine.cells, theirs.cells) and torch.equal(mine.centre, theirs.centre)


def test_the_picks_come_from_the_rankers_shortlist(monkeypatch):
    """The ranker decides which proposals are refined at all: a ranker that favours one direction
    gets its strokes in that direction, a neutral one the map's best."""
    monkeypatch.setattr(shortlist, "SHORTLIST", 12)
    obs, view = _state(1, step=int(SPEC.max_steps * MAP_UNTIL))
    placement = ShortlistPlacement(16, 0.5)
    phi = placement.propose.pixel_features(obs, view)
    gains = placement.propose.rate(phi, view)
    bins, cells = proposal_table(gains)
    listed = set(zip(*(t[0, gains.flatten(1)[0, bins[0] * 256 + cells[0]].topk(12).indices].tolist()
                       for t in (cells, bins)), strict=True))
    neutral = _picks(placement, obs, view, k=1)
    assert int(neutral.cells[0, 0]) in {cell for cell, _ in listed}
    angle = 3
    with torch.no_grad():
        bias = placement.ranker.mix[-1].bias
        bias.zero_()
        bias[angle * len(LENGTHS):(angle + 1) * len(LENGTHS)] = 1e4
    turned = _picks(placement, obs, view, k=1)
    directions = (turned.turn[0, :, 0] * 2 * ANGLES).round().remainder(ANGLES)
    assert not torch.equal(turned.cells, neutral.cells)
    assert torch.all((directions - angle).abs() <= 1)  # the local rounds turn a pick by under a bin


def test_a_bundle_that_uses_up_its_shortlist_goes_on_with_the_maps_best(monkeypatch):
    """Off the shortlist proposals keep the map's order, below every listed one."""
    monkeypatch.setattr(shortlist, "SHORTLIST", 1)
    obs, view = _state(2, step=int(SPEC.max_steps * MAP_UNTIL))
    placement = ShortlistPlacement(16, 0.5)
    gains = placement.propose.rate(placement.propose.pixel_features(obs, view), view)
    picks = _picks(placement, obs, view, k=4)
    cells = picks.cells[0].tolist()
    best_per_cell = gains.flatten(2).amax(1)[0]
    assert len(set(cells)) == 4
    assert all(float(best_per_cell[c]) > float(best_per_cell.median()) for c in cells[1:])


def test_a_shortlist_policy_file_keeps_its_ranker_and_paints(tmp_path):
    torch.manual_seed(0)
    actor = Actor(5, 16, 64, 9, placement="shortlist")
    torch.nn.init.normal_(actor.placement.ranker.mix[-1].weight, std=0.1)
    save_policy(tmp_path / "p.pt", actor, SPEC, 16, "l2")
    loaded = load_policy(tmp_path / "p.pt")
    assert loaded.actor.placement.name == "shortlist" and not loaded.actor.placement.ranker.neutral()
    for name, value in actor.state_dict().items():
        assert torch.equal(loaded.actor.state_dict()[name], value), name
    target = torch.rand(1, 3, 64, 64)
    ctrl, _, canvas = rollout(loaded.actor, target, loaded.spec, reward="l2",
                              **paint_settings(60, loaded.spec, loaded.actor.placement))
    assert ctrl.shape == (1, 60, 3, 2)
    assert float(((canvas - target) ** 2).mean()) < float(((1 - target) ** 2).mean())
    assert Brush().max_length == loaded.spec.brush.max_length
