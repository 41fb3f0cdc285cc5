"""The isophote field: strokes aimed along an image's forms."""

import math

import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from brushbot.perception.structure import isophote_angles


@settings(max_examples=25, deadline=None)
@given(st.floats(min_value=0.05, max_value=math.pi - 0.05))
def test_isophote_of_a_ramp_is_perpendicular_to_its_gradient(theta):
    """A linear ramp rising along direction θ has isophotes at θ + 90° everywhere (mod 180°)."""
    r = torch.arange(32, dtype=torch.float32)
    yy, xx = torch.meshgrid(r, r, indexing="ij")
    ramp = (xx * math.cos(theta) + yy * math.sin(theta)) / 64
    img = ramp.expand(1, 3, 32, 32)
    angle = isophote_angles(img)[0, 8:-8, 8:-8]
    assert angle.min() > 0 and angle.max() <= math.pi + 1e-6
    want = (theta + math.pi / 2) % math.pi
    diff = torch.remainder(angle - want + math.pi / 2, math.pi) - math.pi / 2
    assert diff.abs().max() < 1e-3
