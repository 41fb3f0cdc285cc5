"""Where a planner's content mask comes from: the VGG content mask or the user's own image."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from brushbot.objectives.losses import uses_mask

MaskFn = Callable[[torch.Tensor], torch.Tensor]


def mask_function(reward: str | None) -> MaskFn | None:
    """A function giving VGG content masks ``(B, 1, H, W)`` for target batches, when the reward
    needs one."""
    if reward is None or not uses_mask(reward):
        return None
    from brushbot.perception.content_mask import content_masks

    return content_masks


def user_mask(path: Path | None, size: tuple[int, int]) -> np.ndarray | None:
    """The user's own mask image (white = important) at ``size`` = (H, W), in [0, 1]."""
    if path is None:
        return None
    from brushbot.perception.content_mask import load_mask_image

    return load_mask_image(path, size)
