"""A folder of photos as square targets: which files count, and the one centre crop every study,
evaluation and training run paints from (so their figures are of the same pixels)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from brushbot.core.errors import InputError

IMAGE_SUFFIXES = frozenset({".jpg", ".jpeg", ".png", ".bmp", ".webp", ".tif", ".tiff"})


def list_images(folder: str | Path, limit: int | None = None) -> list[Path]:
    """Image files in ``folder`` in name order (the first ``limit``)."""
    d = Path(folder)
    if not d.is_dir():
        raise InputError(f"{d} is not a folder of images")
    files = sorted(p for p in d.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES and p.is_file())
    if not files:
        raise InputError(f"no images ({', '.join(sorted(IMAGE_SUFFIXES))}) in {d}")
    return files[:limit] if limit else files


def square_target(image: np.ndarray, size: int) -> np.ndarray:
    """The centre square of ``image`` (float RGB in [0, 1]) resized to ``size``², float32 in [0, 1]:
    area averaging when shrinking, cubic when enlarging (the paper's protocol paints 128² targets)."""
    h, w = image.shape[:2]
    s = min(h, w)
    y, x = (h - s) // 2, (w - s) // 2
    crop = image[y : y + s, x : x + s]
    interp = cv2.INTER_AREA if s > size else cv2.INTER_CUBIC
    return np.clip(cv2.resize(crop, (size, size), interpolation=interp), 0.0, 1.0).astype(np.float32)
