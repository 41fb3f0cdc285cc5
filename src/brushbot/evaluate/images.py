"""Loading an evaluation set: a folder of photos as a batch of square target canvases."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from brushbot.core.image_folder import square_target
from brushbot.core.image_io import load_image


def load_targets(paths: list[Path], size: int) -> torch.Tensor:
    """``(B, 3, size, size)`` RGB [0, 1] (:func:`~brushbot.core.image_folder.square_target` of each)."""
    arr = np.stack([square_target(load_image(p), size) for p in paths])
    return torch.from_numpy(arr).permute(0, 3, 1, 2).contiguous()
