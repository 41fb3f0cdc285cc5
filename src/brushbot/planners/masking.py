"""Where a planner's content mask comes from: the VGG content mask or the user's own image."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def photo_mask(image: np.ndarray) -> np.ndarray:
    """The VGG content mask of the whole working photo, as the policies saw it in training; tiles
    take their crop of it (importance relative to the whole picture)."""
    from brushbot.perception.content_mask import content_mask

    return content_mask(image, image.shape[:2], precision="auto")


def user_mask(path: Path | None, size: tuple[int, int]) -> np.ndarray | None:
    """The user's own mask image (white = important) at ``size`` = (H, W), in [0, 1]. Planners
    weight by it as by the content mask: at least ``objectives.losses.MASK_FLOOR`` everywhere, so
    its black part is painted coarsely, not left bare."""
    if path is None:
        return None
    from brushbot.perception.content_mask import load_mask_image

    return load_mask_image(path, size)
