"""Local image structure: the direction along which an image does not change (its isophote).

A painter lays a stroke along a form, not across it. The search planner aims half its candidates
this way, and a policy can take it as the default direction of its strokes.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F

from brushbot.render.cache import cached_tensors


@cached_tensors(maxsize=8)
def _sobel_x(dtype: torch.dtype, device: str) -> torch.Tensor:
    k = torch.tensor([[-1.0, 0.0, 1.0], [-2.0, 0.0, 2.0], [-1.0, 0.0, 1.0]]) / 8
    return k.view(1, 1, 3, 3).to(dtype=dtype, device=device)


def isophote_angles(images: torch.Tensor, smooth: int = 5) -> torch.Tensor:
    """Angle (radians, in (0, π]) of the local isophote per pixel, from the structure tensor of the
    grey image box-smoothed over ``smooth`` pixels: ``(B, 3, H, W)`` → ``(B, H, W)``.

    Pointing along the isophote, the angle's two senses are equivalent; this one has y ≥ 0 (down).
    """
    grey = images.mean(1, keepdim=True)
    kx = _sobel_x(images.dtype, str(images.device))
    padded = F.pad(grey, (1, 1, 1, 1), mode="replicate")
    gx = F.conv2d(padded, kx)
    gy = F.conv2d(padded, kx.transpose(2, 3))
    tensor = torch.cat([gx * gx, gy * gy, gx * gy], 1)
    if smooth > 1:
        p = smooth // 2
        tensor = F.avg_pool2d(F.pad(tensor, (p, p, p, p), mode="replicate"), smooth, stride=1)
    jxx, jyy, jxy = tensor[:, 0], tensor[:, 1], tensor[:, 2]
    gradient = 0.5 * torch.atan2(2 * jxy, jxx - jyy)  # in (−π/2, π/2]
    return gradient + math.pi / 2
