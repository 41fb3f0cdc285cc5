"""The on-disk mask cache: same masks as computing them, served without recomputing, never stale."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from brushbot.perception import mask_cache
from brushbot.perception.content_mask import content_masks


def _images(seed: int) -> torch.Tensor:
    rng = np.random.default_rng(seed)
    base = rng.integers(0, 256, (3, 3, 8, 8), dtype=np.uint8)
    big = np.repeat(np.repeat(base, 8, axis=2), 8, axis=3)  # blocky 64² images, some structure
    return torch.from_numpy(big)


def test_cache_matches_direct_masks_and_is_reused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    imgs = _images(0)
    first = mask_cache.dataset_masks(imgs, tmp_path, precision="float32", batch=2)
    direct = content_masks(imgs.float() / 255.0, precision="float32")
    torch.testing.assert_close(first, direct, atol=1e-5, rtol=0)
    assert len(list(tmp_path.glob("*.npy"))) == 1

    def boom(*args, **kwargs):
        raise AssertionError("recomputed despite the cache")

    monkeypatch.setattr(mask_cache, "feature_mean", boom)
    again = mask_cache.dataset_masks(imgs, tmp_path, precision="float32")
    assert torch.equal(first, again)
    with pytest.raises(AssertionError, match="recomputed"):  # other pixels: a new key
        mask_cache.dataset_masks(_images(1), tmp_path, precision="float32")


def test_key_depends_on_pixels_and_precision() -> None:
    a = _images(0)
    b = a.clone()
    b[0, 0, 0, 0] ^= 1
    assert mask_cache.cache_key(a, "float32") != mask_cache.cache_key(b, "float32")
    assert mask_cache.cache_key(a, "float32") == mask_cache.cache_key(a.clone(), "float32")
    assert mask_cache.cache_key(a, "float32") != mask_cache.cache_key(a, "bfloat16")


def test_masks_are_cached_in_the_one_cache_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("BRUSHBOT_CACHE", str(tmp_path / "cache"))
    mask_cache.dataset_masks(_images(0)[:1], precision="float32")
    assert len(list((tmp_path / "cache" / "masks").glob("*.npy"))) == 1
