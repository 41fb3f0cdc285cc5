"""The learned placement's ranker (agent/proposals/ranker.py, agent/placement/learned.py) and the
mapping of strokes to the map proposals it ranks (agent/proposals/bins.nearest_proposals)."""

import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from brushbot.agent.actions import chord_on_paper
from brushbot.agent.actor import Actor
from brushbot.agent.cells import cell_centres
from brushbot.agent.greedy import GreedyPainter, greedy_spec
from brushbot.agent.policy_file import load_policy, save_policy
from brushbot.agent.proposals.bins import BINS, LENGTHS, bin_turn_length, nearest_proposals
from brushbot.agent.rollout import paint_settings, rollout
from brushbot.core.brush import Brush


def proposal_ctrl(cell: int, b: int, max_length: float) -> torch.Tensor:
    """Control points ``(1, 3, 2)`` of the straight map proposal of bin ``b`` centred on ``cell``."""
    turn, length = bin_turn_length(torch.tensor([b]))
    theta = turn * (2 * torch.pi)
    start, chord = chord_on_paper(cell_centres(16, "cpu")[[cell]], torch.cat([theta.cos(), theta.sin()], -1),
                                  length * (max_length / 2))
    end = start + chord * torch.cat([theta.cos(), theta.sin()], -1)
    return torch.stack([start, (start + end) / 2, end], -2)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 255), st.integers(0, BINS - 1))
def test_a_proposal_maps_back_to_its_cell_and_bin(cell, b):
    """A map proposal well inside the paper (its whole chord drawn) is its own nearest proposal."""
    brush = Brush()
    ctrl = proposal_ctrl(cell, b, brush.max_length)
    cy, cx = divmod(cell, 16)
    half = LENGTHS[b % len(LENGTHS)] * brush.max_length / 2
    centre = torch.tensor([(cx + 0.5) / 16, (cy + 0.5) / 16])
    if ((centre - half) < 0).any() or ((centre + half) > 1).any():
        return  # clipped at the border: a shorter chord, another length bin
    cells, bins = nearest_proposals(ctrl, 16, brush.max_length)
    assert (cells.item(), bins.item()) == (cell, b)


def test_a_stroke_and_its_reverse_are_the_same_proposal():
    ctrl = torch.tensor([[[0.2, 0.3], [0.35, 0.4], [0.5, 0.5]]])
    assert nearest_proposals(ctrl, 16, 0.5) == nearest_proposals(ctrl.flip(-2), 16, 0.5)


def _faces(n: int = 2) -> torch.Tensor:
    g = torch.Generator().manual_seed(3)
    x = torch.rand(n, 3, 4, 4, generator=g)
    return torch.nn.functional.interpolate(x, size=64, mode="bilinear", align_corners=False)


def test_an_untrained_ranker_paints_as_the_greedy_planner(one_thread):
    spec = greedy_spec(Brush(), False)
    learned = Actor(5, 16, 64, spec.actor_channels, placement="learned", max_length=spec.brush.max_length)
    assert not learned.placement.ranker.acts()
    ys = _faces()
    settings_ = paint_settings(40, spec, learned.placement)
    a, _, canvas_a = rollout(learned, ys, spec, reward="l2", **settings_)
    b, _, canvas_b = rollout(GreedyPainter(5, spec.brush), ys, spec, reward="l2", **settings_)
    assert torch.allclose(a, b) and torch.allclose(canvas_a, canvas_b)


def test_a_trained_ranker_changes_the_picks_and_survives_its_policy_file(tmp_path, one_thread):
    spec = greedy_spec(Brush(), False)
    actor = Actor(5, 16, 64, spec.actor_channels, placement="learned", max_length=spec.brush.max_length)
    out = actor.placement.ranker.mix[-1]
    with torch.no_grad():  # a ranker that prefers the shortest strokes everywhere
        out.bias.copy_(torch.tensor([8.0 if b % len(LENGTHS) == len(LENGTHS) - 1 else 0.0 for b in range(BINS)]))
    ys = _faces()
    settings_ = paint_settings(20, spec, actor.placement)
    ctrl, _, _ = rollout(actor, ys, spec, reward="l2", **settings_)
    greedy, _, _ = rollout(GreedyPainter(5, spec.brush), ys, spec, reward="l2", **settings_)
    assert not torch.allclose(ctrl, greedy)
    save_policy(tmp_path / "p.pt", actor, spec, 16, "l2")
    loaded = load_policy(tmp_path / "p.pt")
    assert loaded.actor.placement.name == "learned" and loaded.actor.placement.ranker.acts()
    again, _, _ = rollout(loaded.actor, ys, loaded.spec, reward="l2", **settings_)
    assert torch.equal(again, ctrl)
