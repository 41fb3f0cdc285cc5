"""Content masks for a whole image set, computed once and kept on disk.

A mask depends only on its image, and VGG at 224 px costs ~60 ms per image: 12 minutes for a
12,000-image training set, again at every run, resume or fine-tune. The cache stores each image's
pool3 channel mean (28² floats for a square image, ~3 KB) keyed by a hash of the exact pixels,
the weights, the working scale and the precision actually used, so a stale mask is never served.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from brushbot.core.atomic import atomic_path
from brushbot.core.cache_location import cache_dir
from brushbot.perception.content_mask import (
    REFLECT_PAD,
    WORK_SHORT_SIDE,
    Precision,
    feature_mean,
    masks_from_features,
    use_bf16,
)
from brushbot.perception.vgg import WEIGHTS_NAME
from brushbot.perception.weights_path import weights_file

#: Bump when the mask computation changes in a way the key does not capture.
CACHE_VERSION = 2


def cache_key(images_u8: torch.Tensor, precision: Precision) -> str:
    """Hash of the pixels and of everything that shapes their masks."""
    resolved = "bfloat16" if use_bf16(precision, images_u8.device) else "float32"
    w = weights_file(WEIGHTS_NAME)
    h = hashlib.sha256()
    h.update(f"v{CACHE_VERSION}|{tuple(images_u8.shape)}|{WORK_SHORT_SIDE}|{REFLECT_PAD}|{resolved}|{w.name}|{w.stat().st_size}"
             .encode())
    h.update(np.ascontiguousarray(images_u8.cpu().numpy()).tobytes())
    return h.hexdigest()[:32]


def dataset_masks(images_u8: torch.Tensor, folder: Path | None = None, precision: Precision = "auto",
                  batch: int = 64, progress: Callable[[int, int], None] | None = None) -> torch.Tensor:
    """Masks ``(N, 1, H, W)`` in [0, 1] for uint8 images ``(N, 3, H, W)``; cached in ``folder``
    (default: ``masks/`` in :func:`~brushbot.core.cache_location.cache_dir`)."""
    if images_u8.dtype != torch.uint8 or images_u8.ndim != 4:
        raise ValueError("expected uint8 images (N, 3, H, W)")
    folder = folder or cache_dir() / "masks"
    path = folder / f"{cache_key(images_u8, precision)}.npy"
    n, size = len(images_u8), (int(images_u8.shape[-2]), int(images_u8.shape[-1]))
    if path.is_file():
        means = torch.from_numpy(np.load(path))
        if progress:
            progress(n, n)
    else:
        parts = []
        for lo in range(0, n, batch):
            parts.append(feature_mean(images_u8[lo : lo + batch].float() / 255.0, precision))
            if progress:
                progress(min(lo + batch, n), n)
        means = torch.cat(parts)
        folder.mkdir(parents=True, exist_ok=True)
        with atomic_path(path, suffix=".npy") as tmp:
            np.save(tmp, means.numpy())
    out = torch.empty(n, 1, *size)
    for lo in range(0, n, 1024):
        out[lo : lo + 1024] = masks_from_features(means[lo : lo + 1024], size)
    return out
