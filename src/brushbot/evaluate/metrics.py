"""Image quality metrics over batches: MSE, PSNR, SSIM and content-weighted MSE.

All take ``(B, 3, H, W)`` tensors in [0, 1] and return one value per image ``(B,)``, so a whole
batch of paintings is scored in one call at every stroke checkpoint.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F

#: SSIM constants of Wang et al. 2004 for data in [0, 1].
_C1, _C2 = 0.01**2, 0.03**2


def mse(canvas: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    return (canvas - target).pow(2).flatten(1).mean(1)


def psnr(canvas: torch.Tensor, target: torch.Tensor, floor: float = 1e-10) -> torch.Tensor:
    """Peak signal-to-noise ratio in dB (peak 1); identical images give 100 dB, not infinity."""
    return -10.0 * torch.log10(mse(canvas, target).clamp_min(floor))


def weighted_mse(canvas: torch.Tensor, target: torch.Tensor, weight: torch.Tensor) -> torch.Tensor:
    """MSE with each pixel weighted by ``weight`` ``(B, 1, H, W)`` (the content mask), normalised
    by the total weight, so it is comparable with plain MSE."""
    err = (canvas - target).pow(2).mean(1, keepdim=True)
    return (err * weight).flatten(1).sum(1) / weight.flatten(1).sum(1).clamp_min(1e-12)


def _gaussian(size: int = 11, sigma: float = 1.5) -> torch.Tensor:
    x = torch.arange(size, dtype=torch.float64) - (size - 1) / 2.0
    g = torch.exp(-(x**2) / (2 * sigma**2))
    return g / g.sum()


def ssim(canvas: torch.Tensor, target: torch.Tensor, window: int = 11, sigma: float = 1.5) -> torch.Tensor:
    """Mean SSIM per image (Gaussian 11×11, σ = 1.5, per channel, 'valid' region), as in Wang et al.
    and scikit-image's ``structural_similarity(gaussian_weights=True, use_sample_covariance=False)``."""
    c = canvas.shape[1]
    g = _gaussian(window, sigma).to(canvas)
    kx = g.view(1, 1, 1, -1).expand(c, 1, 1, window)
    ky = g.view(1, 1, -1, 1).expand(c, 1, window, 1)

    def blur(x: torch.Tensor) -> torch.Tensor:
        return F.conv2d(F.conv2d(x, kx, groups=c), ky, groups=c)

    mu_x, mu_y = blur(canvas), blur(target)
    sxx = blur(canvas * canvas) - mu_x**2
    syy = blur(target * target) - mu_y**2
    sxy = blur(canvas * target) - mu_x * mu_y
    s = ((2 * mu_x * mu_y + _C1) * (2 * sxy + _C2)) / ((mu_x**2 + mu_y**2 + _C1) * (sxx + syy + _C2))
    return s.flatten(1).mean(1)


def psnr_from_mse(value: float) -> float:
    return -10.0 * math.log10(max(value, 1e-10))
