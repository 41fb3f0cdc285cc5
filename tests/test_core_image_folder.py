"""One image-folder loader: which files of a folder are photos, and the one square crop."""

import cv2
import numpy as np
import pytest
from PIL import Image

from brushbot.core.errors import InputError
from brushbot.core.image_folder import list_images, square_target


def _png(path, h=8, w=8, value=0):
    Image.fromarray(np.full((h, w, 3), value, np.uint8)).save(path, format="PNG")


def test_photos_are_listed_in_name_order_and_the_rest_left_out(tmp_path):
    for name in ("b.png", "a.JPG", "c.webp"):
        _png(tmp_path / name)
    (tmp_path / "notes.txt").write_text("not a photo")
    (tmp_path / "d.png").mkdir()  # a folder named like a photo
    assert [p.name for p in list_images(tmp_path)] == ["a.JPG", "b.png", "c.webp"]
    assert [p.name for p in list_images(tmp_path, limit=2)] == ["a.JPG", "b.png"]


def test_a_missing_or_empty_folder_is_a_one_line_input_error(tmp_path):
    with pytest.raises(InputError, match="is not a folder of images"):
        list_images(tmp_path / "missing")
    (tmp_path / "readme.md").write_text("")
    with pytest.raises(InputError, match="no images"):
        list_images(tmp_path)


def test_the_target_is_the_centre_square_area_averaged_when_shrinking():
    image = np.zeros((12, 20, 3), np.float32)
    image[:, 4:16] = 1.0  # the centre 12 × 12 square is white, the sides black
    image[:, 4:10, 0] = 0.5
    out = square_target(image, 6)
    assert out.shape == (6, 6, 3) and out.dtype == np.float32
    np.testing.assert_array_equal(out[..., 1:], 1.0)  # no black from the sides
    np.testing.assert_allclose(out[:, :3, 0], 0.5)  # 2 × 2 blocks averaged
    np.testing.assert_allclose(out[:, 3:, 0], 1.0)


def test_a_small_photo_is_enlarged_by_cubic_interpolation_and_kept_in_range():
    rng = np.random.default_rng(0)
    image = rng.random((10, 10, 3)).astype(np.float32)
    out = square_target(image, 32)
    expected = np.clip(cv2.resize(image, (32, 32), interpolation=cv2.INTER_CUBIC), 0.0, 1.0)
    np.testing.assert_array_equal(out, expected)
    assert out.min() >= 0.0 and out.max() <= 1.0
