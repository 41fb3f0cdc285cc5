"""Where a viewer looks: the content mask's paint weight, raised on the faces MTCNN finds."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from brushbot.core.image_io import load_image, resize_to_width
from brushbot.objectives.losses import MASK_FLOOR
from brushbot.planners.focus import FACE_GAIN, FACE_MARGIN, face_boxes, face_map, focus_map

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "grace_hopper.jpg"


def test_a_face_box_lights_its_grown_square_and_nothing_far_from_it():
    m = face_map((100, 200), np.array([[50.0, 20.0, 90.0, 60.0]]))
    grow = FACE_MARGIN * 40
    assert m[40, 70] == 1.0 and m[int(20 - grow) + 1, int(50 - grow) + 1] == 1.0
    assert m[95, 190] == 0.0 and m[40, 10] == 0.0
    assert face_map((10, 10), np.zeros((0, 4))).max() == 0.0


def test_focus_is_the_paint_weight_raised_on_faces():
    mask = np.zeros((20, 20), np.float32)
    mask[:, 10:] = 1.0
    faces = np.zeros_like(mask)
    faces[:5, :5] = 1.0
    f = focus_map(mask, faces)
    assert f[10, 15] == pytest.approx(1.0) and f[10, 5] == pytest.approx(MASK_FLOOR)
    assert f[2, 2] == pytest.approx(MASK_FLOOR * (1 + FACE_GAIN))
    assert np.array_equal(focus_map(mask), f * (faces == 0) + focus_map(mask) * (faces == 1))


def test_the_bundled_detector_finds_the_example_portraits_face():
    img = resize_to_width(load_image(EXAMPLE), 256)
    boxes = face_boxes(img)
    assert len(boxes) >= 1
    x0, y0, x1, y1 = boxes[0]
    h, w = img.shape[:2]
    assert 0 <= x0 < x1 <= w and 0 <= y0 < y1 <= h
    assert 0.1 * w < x1 - x0 < 0.8 * w  # a face, not the whole picture or a speck
