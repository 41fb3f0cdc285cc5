import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from brushbot.core.brush import Brush, Canvas
from brushbot.core.geometry import arc_length, bezier_points, shorten, split_at
from brushbot.core.painting import Painting

coord = st.floats(-0.5, 1.5, allow_nan=False)
ctrl_st = st.lists(coord, min_size=6, max_size=6).map(lambda v: np.array(v).reshape(3, 2))


@settings(max_examples=200, deadline=None)
@given(ctrl_st, st.floats(0.05, 1.0))
def test_shortened_curves_respect_the_limit_and_follow_the_original(ctrl, limit):
    out = shorten(ctrl[None], limit)[0]
    assert arc_length(out) <= limit + 1e-3 * max(1.0, limit)
    # the shortened curve is the first part of the original: its points lie on the original
    fine = bezier_points(ctrl, np.linspace(0, 1, 2001))
    for p in bezier_points(out, np.linspace(0, 1, 9)):
        assert np.min(np.linalg.norm(fine - p, axis=1)) < 2e-3
    if arc_length(ctrl) <= limit:
        np.testing.assert_allclose(out, ctrl)


def test_split_at_one_is_identity_and_at_half_is_half_as_long_for_a_line():
    line = np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]])
    np.testing.assert_allclose(split_at(line, np.array(1.0)), line)
    assert abs(arc_length(split_at(line, np.array(0.5))) - 0.5) < 1e-6


@settings(max_examples=50, deadline=None)
@given(st.lists(ctrl_st, min_size=1, max_size=20))
def test_paintings_never_hold_a_stroke_longer_than_the_brush_allows(ctrls):
    brush = Brush()
    p = Painting.from_arrays(Canvas(), brush, np.stack(ctrls), np.zeros((len(ctrls), 3)))
    assert (p.lengths() <= brush.max_length + 1e-3).all()
    assert np.allclose(p.widths, brush.width)


def test_brush_defaults_are_the_papers():
    b = Brush()
    assert b.width == 0.05 and b.max_length == 0.5
    assert Canvas().width_mm == 200.0 and Canvas().background == (1.0, 1.0, 1.0)
