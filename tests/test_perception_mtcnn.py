"""MTCNN: known faces are found where they are, made-up non-faces are not, batching is exact."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
import torch.nn.functional as F

from brushbot.core.image_io import load_image
from brushbot.perception.boxes import crops, nms, regress, square
from brushbot.perception.mtcnn import MTCNN, MTCNNConfig
from brushbot.perception.mtcnn_nets import load_mtcnn_nets

EXAMPLES = Path(__file__).parents[1] / "examples"


pytestmark = pytest.mark.usefixtures("one_thread")


@pytest.fixture(scope="module")
def mtcnn() -> MTCNN:
    return MTCNN()


def non_faces() -> np.ndarray:
    """Images with no face in them, made here: flat, noise, gradient, checkerboard, stripes."""
    rng = np.random.default_rng(7)
    yy, xx = np.mgrid[0:128, 0:128] / 127.0
    grey = np.full((128, 128, 3), 0.6)
    noise = rng.random((128, 128, 3))
    grad = np.stack([xx, yy, 1 - xx], -1)
    checker = np.repeat(((np.floor(xx * 8) + np.floor(yy * 8)) % 2)[..., None], 3, -1)
    stripes = np.repeat((0.5 + 0.5 * np.sin(xx * 40))[..., None], 3, -1)
    return np.stack([grey, noise, grad, checker, stripes]).astype(np.float32)


@pytest.mark.parametrize("name, centre", [("astronaut.png", (110, 58)), ("grace_hopper.jpg", (130, 112))])
def test_finds_known_faces_where_they_are(mtcnn: MTCNN, name: str, centre: tuple[int, int]) -> None:
    image = load_image(EXAMPLES / name)
    result = mtcnn.detect(image)[0]
    assert result.prob > 0.99
    assert len(result.boxes) == 1
    box = result.boxes[0] / result.scale
    cx, cy = (box[:2] + box[2:]) / 2
    assert abs(cx - centre[0]) < 12 and abs(cy - centre[1]) < 12
    left_eye, right_eye, nose, mouth_l, mouth_r = result.landmarks[0] / result.scale
    assert left_eye[0] < nose[0] < right_eye[0]
    assert max(left_eye[1], right_eye[1]) < nose[1] < min(mouth_l[1], mouth_r[1])


def test_non_faces_are_rejected(mtcnn: MTCNN) -> None:
    results = mtcnn.detect(non_faces())
    assert all(r.prob <= 0.5 and len(r.boxes) == 0 for r in results), [r.prob for r in results]


def test_a_moved_face_is_found_at_its_new_place(mtcnn: MTCNN) -> None:
    face = load_image(EXAMPLES / "astronaut.png")[20:100, 70:150]  # 80 px around the face
    canvas = np.full((200, 200, 3), 0.8, dtype=np.float32)
    canvas[110:190, 10:90] = face
    result = mtcnn.detect(canvas)[0]
    assert result.prob > 0.9
    cx, cy = ((result.boxes[0][:2] + result.boxes[0][2:]) / 2) / result.scale
    assert 10 < cx < 90 and 110 < cy < 190


def test_batch_results_equal_single_results(mtcnn: MTCNN) -> None:
    face = torch.from_numpy(load_image(EXAMPLES / "astronaut.png")).permute(2, 0, 1)[None]
    face = F.interpolate(face, size=(128, 128), mode="area")
    batch = torch.cat([face, torch.from_numpy(non_faces()[1:3]).permute(0, 3, 1, 2), face.flip(-1)])
    together = mtcnn.detect(batch)
    alone = [mtcnn.detect(batch[i : i + 1])[0] for i in range(len(batch))]
    for a, b in zip(together, alone, strict=True):
        assert a.prob == pytest.approx(b.prob, abs=1e-5)
        np.testing.assert_allclose(a.boxes, b.boxes, atol=1e-3)
    assert together[0].prob > 0.99 and together[3].prob > 0.99  # mirrored face too


def test_threshold_only_filters_boxes() -> None:
    image = load_image(EXAMPLES / "grace_hopper.jpg")
    strict = MTCNN(MTCNNConfig(threshold=0.999999)).detect(image)[0]
    loose = MTCNN(MTCNNConfig(threshold=0.5)).detect(image)[0]
    assert strict.prob == pytest.approx(loose.prob)
    assert len(strict.boxes) == 0 and len(loose.boxes) == 1


def test_min_face_limits_the_pyramid() -> None:
    m = MTCNN(MTCNNConfig(min_face=30))
    scales = m._pyramid(128, 128)
    assert scales[0] == pytest.approx(0.4) and all(128 * s >= 12 for s in scales)
    assert len(MTCNN(MTCNNConfig(min_face=60))._pyramid(128, 128)) < len(scales)


def test_network_shapes() -> None:
    pnet, rnet, onet = load_mtcnn_nets()
    prob, reg = pnet(torch.zeros(2, 3, 12, 12))
    assert prob.shape == (2, 1, 1) and reg.shape == (2, 4, 1, 1)
    p, r = rnet(torch.zeros(3, 3, 24, 24))
    assert p.shape == (3,) and r.shape == (3, 4)
    p, r, lm = onet(torch.zeros(3, 3, 48, 48))
    assert p.shape == (3,) and r.shape == (3, 4) and lm.shape == (3, 10)
    assert torch.all((p >= 0) & (p <= 1))


def test_nms_union_min_and_groups() -> None:
    boxes = np.array([[0, 0, 10, 10], [1, 1, 11, 11], [20, 20, 30, 30], [2, 2, 6, 6], [0, 0, 10, 10]], float)
    scores = np.array([0.9, 0.8, 0.7, 0.6, 0.95])
    groups = np.array([0, 0, 0, 0, 1])
    keep = nms(boxes, scores, groups, 0.5)
    assert sorted(keep.tolist()) == [0, 2, 3, 4]  # box 1 overlaps box 0 (IoU 0.68); box 4 is another image
    keep_min = nms(boxes, scores, groups, 0.5, method="min")
    assert sorted(keep_min.tolist()) == [0, 2, 4]  # box 3 lies inside box 0


def test_square_and_regress() -> None:
    b = np.array([[10.0, 20.0, 30.0, 60.0]])
    np.testing.assert_allclose(square(b), [[0.0, 20.0, 40.0, 60.0]])
    np.testing.assert_allclose(regress(b, np.array([[0.1, -0.25, 0.0, 0.5]])), [[12.0, 10.0, 30.0, 80.0]])


def test_crops_are_exact_area_resamples() -> None:
    rng = np.random.default_rng(1)
    img = torch.from_numpy(rng.random((2, 3, 40, 40))).float() * 255
    boxes = np.array([[4.0, 8.0, 28.0, 32.0], [0.0, 0.0, 40.0, 40.0]])
    out = crops(img, boxes, np.array([0, 1]), 12)
    expect0 = F.avg_pool2d(img[0:1, :, 8:32, 4:28], 2)[0]
    # 40 → 12 is fractional (3⅓ px per cell): ×3 nearest upsampling then 10×10 means is exact.
    expect1 = F.avg_pool2d(img[1:2].repeat_interleave(3, -1).repeat_interleave(3, -2), 10)[0]
    torch.testing.assert_close(out[0], expect0, atol=1e-3, rtol=0)
    torch.testing.assert_close(out[1], expect1, atol=1e-3, rtol=0)


def test_crops_clip_or_pad_outside_the_image() -> None:
    img = torch.full((1, 3, 10, 10), 100.0)
    box = np.array([[-10.0, 0.0, 10.0, 10.0]])  # left half outside
    padded = crops(img, box, np.array([0]), 4, clip=False)
    clipped = crops(img, box, np.array([0]), 4, clip=True)
    assert torch.allclose(padded[0, :, :, :2], torch.zeros(1))
    assert torch.allclose(padded[0, :, :, 2:], torch.full((3, 4, 2), 100.0))
    assert torch.allclose(clipped, torch.full_like(clipped, 100.0))
