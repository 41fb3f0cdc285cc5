"""Loading an evaluation set: a folder of photos as square target canvases."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import torch

from brushbot.core.errors import InputError
from brushbot.core.image_io import load_image

SUFFIXES = {".jpg", ".jpeg", ".png", ".bmp", ".webp", ".tif", ".tiff"}


def list_images(folder: str | Path, limit: int | None = None) -> list[Path]:
    """Image files in ``folder`` in name order (the first ``limit``)."""
    d = Path(folder)
    if not d.is_dir():
        raise InputError(f"{d} is not a folder of images")
    files = sorted(p for p in d.iterdir() if p.suffix.lower() in SUFFIXES and p.is_file())
    if not files:
        raise InputError(f"no images ({', '.join(sorted(SUFFIXES))}) in {d}")
    return files[:limit] if limit else files


def square_target(image: np.ndarray, size: int) -> np.ndarray:
    """Centre square crop resized to ``size``² (the paper's protocol paints 128² targets)."""
    h, w = image.shape[:2]
    s = min(h, w)
    y, x = (h - s) // 2, (w - s) // 2
    crop = image[y : y + s, x : x + s]
    interp = cv2.INTER_AREA if s > size else cv2.INTER_CUBIC
    return np.clip(cv2.resize(crop, (size, size), interpolation=interp), 0.0, 1.0).astype(np.float32)


def load_targets(paths: list[Path], size: int) -> torch.Tensor:
    """``(B, 3, size, size)`` RGB [0, 1]."""
    arr = np.stack([square_target(load_image(p), size) for p in paths])
    return torch.from_numpy(arr).permute(0, 3, 1, 2).contiguous()
