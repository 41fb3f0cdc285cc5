"""The proposal map (agent/proposals.py) and its training target (learning/proposal_loss.py)."""

import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from brushbot.agent.actions import decode
from brushbot.agent.actor import Actor
from brushbot.agent.proposals import ANGLES, BINS, LENGTHS, bin_turn_length, proposal_actions, select_proposals
from brushbot.core.brush import Brush
from brushbot.learning.proposal_loss import GAIN_UNITS, gain_targets, proposal_loss
from brushbot.objectives.losses import image_loss
from brushbot.render.fitted import composite_fitted
from brushbot.render.raster import blank


def test_selection_takes_the_best_cells_and_their_best_bins():
    gains = torch.zeros(1, BINS, 16, 16)
    gains[0, 7, 3, 4] = 5.0   # best
    gains[0, 2, 3, 5] = 4.0   # a neighbour of the best: suppressed
    gains[0, 11, 10, 10] = 3.0
    cells, bins = select_proposals(gains, 2)
    assert cells.tolist() == [[3 * 16 + 4, 10 * 16 + 10]]
    assert bins.tolist() == [[7, 11]]


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 8))
def test_selected_cells_are_distinct_and_never_neighbours(seed, k):
    gains = torch.rand(2, BINS, 16, 16, generator=torch.Generator().manual_seed(seed))
    cells, _ = select_proposals(gains, k, explore=0.5, generator=torch.Generator().manual_seed(seed))
    for row in cells.tolist():
        ys, xs = [c // 16 for c in row], [c % 16 for c in row]
        for i in range(k):
            for j in range(i):
                assert max(abs(ys[i] - ys[j]), abs(xs[i] - xs[j])) > 1


def test_bins_cover_half_a_turn_and_every_length():
    turn, length = bin_turn_length(torch.arange(BINS))
    assert sorted(set(turn.flatten().tolist())) == [a / (2 * ANGLES) for a in range(ANGLES)]
    assert torch.allclose(length.flatten().unique(), torch.tensor(sorted(LENGTHS)))


def test_proposals_are_straight_strokes_centred_on_their_cells():
    brush = Brush()
    cells = torch.tensor([[8 * 16 + 8, 7 * 16 + 9, 8 * 16 + 6]])
    bins = torch.tensor([[0, 5, 13]])
    ctrl = decode(proposal_actions(cells, bins, 16, brush.max_length), brush)
    centre = (torch.stack([cells % 16, cells // 16], -1).float() + 0.5) / 16
    assert torch.allclose((ctrl[..., 0, :] + ctrl[..., 2, :]) / 2, centre, atol=1e-5)
    assert torch.allclose(ctrl[..., 1, :], centre, atol=1e-5)  # no bend
    _, length = bin_turn_length(bins)
    chord = (ctrl[..., 2, :] - ctrl[..., 0, :]).norm(dim=-1)
    assert torch.allclose(chord, length[..., 0] * brush.max_length, atol=1e-5)


def test_gain_targets_are_the_loss_decrease_of_painting_the_proposal():
    """For an L1 loss the scorer's colour is the one the environment paints with, so the target is
    exactly the reward (in map units) of painting that one stroke."""
    torch.manual_seed(0)
    brush = Brush()
    y = torch.rand(2, 3, 64, 64)
    mask = torch.rand(2, 1, 64, 64)
    canvas = blank(2, 64, 64)
    cells, bins = torch.tensor([[40], [200]]), torch.tensor([[3], [20]])
    got = gain_targets(cells, bins, canvas, y, mask, "cm-l1", brush, 16)
    ctrl = decode(proposal_actions(cells, bins, 16, brush.max_length), brush)
    after, _ = composite_fitted(canvas, ctrl, y, brush)
    want = (image_loss("cm-l1", canvas, y, mask) - image_loss("cm-l1", after, y, mask)) * GAIN_UNITS
    assert torch.allclose(got[:, 0], want, rtol=1e-3, atol=1e-5)


def test_the_map_learns_the_gains_of_a_fixed_painting():
    torch.manual_seed(0)
    actor = Actor(5, 8, 64, 9, direction="proposed")
    y = torch.rand(2, 3, 64, 64)
    canvas = blank(2, 64, 64)
    from brushbot.agent.observation import EnvSpec, observe

    obs = observe(canvas, y, torch.zeros(2), EnvSpec())
    opt = torch.optim.Adam(actor.parameters(), lr=3e-3)
    gen = torch.Generator().manual_seed(1)
    losses = []
    for _ in range(40):
        loss = proposal_loss(actor.proposals(obs), canvas, y, None, "l2", Brush(), 32, gen)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(float(loss.detach()))
    assert sum(losses[-5:]) < 0.5 * sum(losses[:5])


def test_a_neutral_head_paints_exactly_the_proposals():
    torch.manual_seed(0)
    actor = Actor(5, 8, 64, 9, direction="proposed", max_length=0.5)
    with torch.no_grad():
        actor.head[2].weight.zero_()
        actor.head[2].bias.zero_()
        obs = torch.rand(3, 9, 64, 64)
        a = actor(obs)
        cells, bins = select_proposals(actor.proposals(obs), 5)
    assert torch.allclose(a, proposal_actions(cells, bins, 16, 0.5), atol=1e-5)

