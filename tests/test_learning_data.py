"""Training images: the evaluation's square targets, quantised, cached where the cache lives."""

import numpy as np
import pytest
from PIL import Image

from brushbot.core.image_folder import list_images
from brushbot.evaluate.images import load_targets
from brushbot.learning import data


def _photos(folder):
    folder.mkdir()
    rng = np.random.default_rng(0)
    for name, (h, w) in {"wide.png": (40, 70), "small.png": (20, 20), "tall.jpg": (90, 50)}.items():
        Image.fromarray(rng.integers(0, 256, (h, w, 3), dtype=np.uint8)).save(folder / name)
    return folder


def test_training_images_are_the_evaluation_targets_quantised_and_cached(tmp_path, monkeypatch):
    monkeypatch.setenv("BRUSHBOT_CACHE", str(tmp_path / "cache"))
    folder = _photos(tmp_path / "photos")
    images = data.load_folder(folder, 32)  # shrinks two photos, enlarges one
    targets = load_targets(list_images(folder), 32).numpy()
    np.testing.assert_array_equal(images.numpy(), np.clip(targets * 255 + 0.5, 0, 255).astype(np.uint8))
    assert [p.name for p in (tmp_path / "cache").iterdir()] == [next((tmp_path / "cache").glob("images-*.npy")).name]

    def boom(*args, **kwargs):
        raise AssertionError("decoded again despite the cache")

    monkeypatch.setattr(data, "load_image", boom)
    assert np.array_equal(data.load_folder(folder, 32).numpy(), images.numpy())
    with pytest.raises(AssertionError, match="decoded again"):  # another size: another key
        data.load_folder(folder, 16)
