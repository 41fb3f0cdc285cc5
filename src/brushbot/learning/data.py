"""Training images: a folder of photos loaded once into a compact uint8 tensor (and cached)."""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from brushbot.core.errors import InputError
from brushbot.core.image_io import load_image

IMAGE_SUFFIXES = {".jpg", ".jpeg", ".png", ".bmp", ".webp", ".tif", ".tiff"}


def cache_dir() -> Path:
    return Path(os.environ.get("BRUSHBOT_CACHE", Path.home() / ".cache" / "brushbot"))


def list_images(folder: str | Path, limit: int | None = None) -> list[Path]:
    p = Path(folder)
    if not p.is_dir():
        raise InputError(f"{p} is not a folder of images")
    files = sorted(f for f in p.iterdir() if f.suffix.lower() in IMAGE_SUFFIXES)
    if not files:
        raise InputError(f"{p} holds no images")
    return files[:limit] if limit else files


def square_crop(img: np.ndarray) -> np.ndarray:
    h, w = img.shape[:2]
    s = min(h, w)
    y, x = (h - s) // 2, (w - s) // 2
    return img[y : y + s, x : x + s]


def load_folder(folder: str | Path, size: int, limit: int | None = None,
                progress: Callable[[int, int], None] | None = None) -> torch.Tensor:
    """All images of a folder, centre-cropped square and resized: uint8 ``(N, 3, size, size)``.

    The result is cached under ``~/.cache/brushbot`` keyed by the file list and size, since
    decoding 12,000 JPEGs costs more than a training minute.
    """
    import cv2

    files = list_images(folder, limit)
    key = hashlib.sha256(("\n".join(str(f.resolve()) for f in files) + f"|{size}").encode()).hexdigest()[:16]
    cached = cache_dir() / f"images-{key}.npy"
    if cached.exists():
        return torch.from_numpy(np.load(cached))
    out = np.empty((len(files), 3, size, size), dtype=np.uint8)
    for i, f in enumerate(files):
        img = square_crop(load_image(f))
        img = cv2.resize(img, (size, size), interpolation=cv2.INTER_AREA)
        out[i] = np.clip(img * 255 + 0.5, 0, 255).astype(np.uint8).transpose(2, 0, 1)
        if progress:
            progress(i + 1, len(files))
    cached.parent.mkdir(parents=True, exist_ok=True)
    tmp = cached.with_suffix(".tmp.npy")
    np.save(tmp, out)
    os.replace(tmp, cached)
    return torch.from_numpy(out)
