"""Choosing a bundle's strokes from the gain map (planners/greedy/proposals/selection.py): the best
cells, never two that overlap."""

import math

import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from brushbot.planners.greedy.proposals.bins import BINS, bin_turn_length
from brushbot.planners.greedy.proposals.selection import select_proposals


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


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(2, 12))
def test_selected_strokes_never_overlap(seed, k):
    """No two strokes of a bundle come closer than the overlap distance (their gains were each
    counted as if painted alone)."""
    from brushbot.planners.greedy.proposals.selection import OVERLAP_DISTANCE, segment_distance

    gains = torch.rand(2, BINS, 16, 16, generator=torch.Generator().manual_seed(seed))
    cells, bins = select_proposals(gains, k, explore=0.5, generator=torch.Generator().manual_seed(seed))
    centre = (torch.stack([cells % 16, cells // 16], -1).double() + 0.5) / 16
    turn, length = bin_turn_length(bins)
    theta = turn.double() * 2 * math.pi
    half = torch.cat([theta.cos(), theta.sin()], -1) * (length.double() * 0.25)
    a, b = centre - half, centre + half
    for row in range(2):
        for i in range(k):
            for j in range(i):
                assert segment_distance(a[row, i], b[row, i], a[row, j], b[row, j]) >= OVERLAP_DISTANCE - 1e-9


def test_the_overlap_table_measures_every_offset_as_a_direct_float64_measurement_does():
    """The table measures half the offsets and mirrors the rest (both chords are symmetric about
    their middles): the same as measuring every offset, in float64, one by one."""
    from brushbot.planners.greedy.proposals.bins import bin_table
    from brushbot.planners.greedy.proposals.selection import OVERLAP_DISTANCE, overlap_table, segment_distance

    grid, suppress = 5, 1
    clash, rel = overlap_table(grid, suppress, "cpu", 0.5)
    turn, length = bin_table("cpu").double().unbind(-1)
    half = (length * 0.25)[:, None] * torch.stack([(turn * 2 * torch.pi).cos(), (turn * 2 * torch.pi).sin()], -1)
    w = 2 * grid - 1
    for index in range(w * w):
        dy, dx = divmod(index, w)
        o = torch.tensor([dx - grid + 1, dy - grid + 1], dtype=torch.float64) / grid
        want = segment_distance(-half[:, None], half[:, None], o - half[None], o + half[None]) < OVERLAP_DISTANCE
        if abs(dx - grid + 1) <= suppress and abs(dy - grid + 1) <= suppress:
            want[:] = True
        assert torch.equal(clash[:, :, index], want), index
    assert clash.shape == (BINS, BINS, w * w) and rel[0, grid * grid - 1] == w * w - 1
