"""Line means along strokes (planners/greedy/proposals/lines.py): what the gain map and its local rounds
read the closed-form features by."""

import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from brushbot.planners.greedy.proposals.bins import ANGLES


@settings(max_examples=25, deadline=None)
@given(st.floats(0.3, 0.7), st.floats(0.3, 0.7), st.floats(0.0, 1.0), st.floats(0.05, 0.4),
       st.floats(-2.0, 2.0), st.floats(-2.0, 2.0))
def test_line_means_of_a_linear_ramp_are_its_value_at_the_middle(cx, cy, turn, length, a, b):
    """Bilinear samples of a plane are exact and symmetric about the middle, so the mean along any
    line inside the canvas is the plane's value there."""
    from brushbot.planners.greedy.proposals.lines import line_means

    s = 64
    coords = (torch.arange(s, dtype=torch.float64) + 0.5) / s
    yy, xx = torch.meshgrid(coords, coords, indexing="ij")
    phi = (a * xx + b * yy + 1.0)[None, None]
    got = line_means(phi, torch.tensor([[[cx, cy]]], dtype=torch.float64),
                     torch.tensor([[[turn]]], dtype=torch.float64), torch.tensor([[[length]]], dtype=torch.float64))
    assert abs(float(got) - (a * cx + b * cy + 1.0)) < 1e-6


def test_nested_line_means_are_the_line_means_of_each_length():
    """One set of nearest-first samples gives every local length: the nearest m of them are m
    evenly spaced samples along a line m / LINE_SAMPLES of the longest."""
    from brushbot.planners.greedy.proposals.lines import LINE_SAMPLES, line_means
    from brushbot.planners.greedy.proposals.local_rounds import LOCAL_COUNTS, nested_line_means

    g = torch.Generator().manual_seed(3)
    phi = torch.rand(2, 4, 64, 64, generator=g, dtype=torch.float64)
    centre = 0.3 + 0.4 * torch.rand(2, 5, 2, generator=g, dtype=torch.float64)
    turn = torch.rand(2, 5, 1, generator=g, dtype=torch.float64)
    got = nested_line_means(phi, centre, turn, 0.5)
    assert got.shape == (2, 5, len(LOCAL_COUNTS), 4)
    for col, m in enumerate(LOCAL_COUNTS):
        want = line_means(phi, centre, turn, torch.full_like(turn, 0.5 * m / LINE_SAMPLES), samples=m)
        assert torch.allclose(got[:, :, col], want, atol=1e-6)


def test_a_line_past_the_border_is_rated_by_its_part_on_the_picture():
    """Samples off the picture count as zeros in a line's means; with the part on the picture
    given, the gain is that of the samples on it, over the whole line."""
    from brushbot.planners.greedy.proposals.closed_form import CLOSED_FORM, closed_form_features, closed_form_gain

    torch.manual_seed(0)
    obs = torch.rand(1, 10, 1, 12)
    feats = closed_form_features(obs)[0, :, 0].t()  # (12 samples, 9)
    on = feats[:8]  # 8 of 12 samples on the picture, the rest read as zeros
    diluted = torch.cat([on, torch.zeros(4, CLOSED_FORM)]).mean(0)
    got = closed_form_gain(diluted, torch.tensor(8 / 12))
    want = closed_form_gain(on.mean(0)) * (8 / 12)
    assert torch.allclose(got, want, atol=1e-6)
    assert not torch.allclose(closed_form_gain(diluted), want, atol=1e-3)  # the old, darkened colour


def test_the_line_matrix_reads_what_sampling_every_line_reads():
    """Every row of the sparse line matrix is the mean of grid_sample's bilinear samples (zero
    outside the picture) nearest its cell's centre, for the policies' 16² grid and the greedy
    planner's 32²; a grid that does not divide the features is refused."""
    import pytest
    import torch.nn.functional as F

    from brushbot.planners.greedy.proposals.lines import LINE_SAMPLES, length_counts, line_mean_matrix, line_points

    size = 64
    phi = torch.rand(1, 3, size, size, generator=torch.Generator().manual_seed(3))
    for grid, max_length in ((16, 0.5), (32, 0.5), (16, 0.3)):
        pts = line_points(grid, max_length, "cpu").view(1, 1, -1, 2)
        samples = F.grid_sample(phi, pts, align_corners=False).view(3, grid * grid, ANGLES, LINE_SAMPLES)
        want = torch.stack([samples[..., :n].mean(-1) for n in length_counts()], -1).reshape(3, -1)
        got = (line_mean_matrix(grid, max_length, size, "cpu") @ phi.view(3, -1).t()).t()
        assert torch.allclose(got, want, atol=1e-5), (grid, max_length)
    with pytest.raises(ValueError, match="divide"):
        line_mean_matrix(24, 0.5, size, "cpu")
