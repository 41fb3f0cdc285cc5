"""Training images: a folder of photos loaded once into a compact uint8 tensor (and cached)."""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from brushbot.core.atomic import atomic_path
from brushbot.core.cache_location import cache_dir
from brushbot.core.image_folder import list_images, square_target
from brushbot.core.image_io import load_image

#: Part of the cache key: the resize rule of :func:`~brushbot.core.image_folder.square_target`
#: (area when shrinking, cubic when enlarging), so pixels resized by another rule are never served.
RESIZE_RULE = "area-down-cubic-up"


def load_folder(folder: str | Path, size: int, limit: int | None = None,
                progress: Callable[[int, int], None] | None = None) -> torch.Tensor:
    """All images of a folder as :func:`~brushbot.core.image_folder.square_target` makes them,
    quantised: uint8 ``(N, 3, size, size)``.

    The result is cached in :func:`~brushbot.core.cache_location.cache_dir` keyed by the file list
    and size, since decoding 12,000 JPEGs costs more than a training minute.
    """
    files = list_images(folder, limit)
    key = hashlib.sha256(("\n".join(str(f.resolve()) for f in files) + f"|{size}|{RESIZE_RULE}").encode())
    cached = cache_dir() / f"images-{key.hexdigest()[:16]}.npy"
    if cached.exists():
        return torch.from_numpy(np.load(cached))
    out = np.empty((len(files), 3, size, size), dtype=np.uint8)
    for i, f in enumerate(files):
        img = square_target(load_image(f), size)
        out[i] = np.clip(img * 255 + 0.5, 0, 255).astype(np.uint8).transpose(2, 0, 1)
        if progress:
            progress(i + 1, len(files))
    with atomic_path(cached) as tmp:
        np.save(tmp, out)
    return torch.from_numpy(out)
