"""Averaging a picture down to the size the agent works at (its observation, its map's features)."""

from __future__ import annotations

import torch
import torch.nn.functional as F


def downsample(x: torch.Tensor, size: int) -> torch.Tensor:
    """``x`` ``(B, C, H, W)`` averaged down to ``size``² (unchanged when it is that size already)."""
    if x.shape[-1] == size:
        return x
    if x.shape[-1] % size == 0 and x.shape[-2] % size == 0:  # exact box filter, much faster
        return F.avg_pool2d(x, x.shape[-1] // size)
    return F.adaptive_avg_pool2d(x, size)
