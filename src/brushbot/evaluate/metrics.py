"""Image quality metrics over batches: MSE, PSNR, SSIM and content-weighted MSE.

All take ``(B, 3, H, W)`` tensors in [0, 1] and return one value per image ``(B,)``, so a whole
batch of paintings is scored in one call at every stroke checkpoint.
"""

from __future__ import annotations

import torch

from brushbot.objectives.losses import mse  # the one definition; psnr and the runner's scores use it

#: SSIM constants of Wang et al. 2004 for data in [0, 1].
_C1, _C2 = 0.01**2, 0.03**2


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


def _band(g: torch.Tensor, size: int) -> torch.Tensor:
    """The 'valid' 1-D convolution with ``g`` over ``size`` samples as a ``(size−n+1, size)`` matrix."""
    n = len(g)
    m = torch.zeros(size - n + 1, size, dtype=g.dtype)
    for k in range(n):
        m.diagonal(k).copy_(g[k].expand(size - n + 1))
    return m


def _blur_valid(x: torch.Tensor, g: torch.Tensor) -> torch.Tensor:
    """Separable 'valid' Gaussian blur over the last two dims as two matrix products (``Gy·x·Gxᵀ``):
    a GEMM is far faster on the CPU than ``conv2d`` with 1×11 single-channel kernels."""
    h, w = x.shape[-2:]
    gy, gx = _band(g, h).to(x), _band(g, w).to(x)
    return gy @ (x @ gx.T)


def ssim(canvas: torch.Tensor, target: torch.Tensor, window: int = 11, sigma: float = 1.5) -> torch.Tensor:
    """Mean SSIM per image (Gaussian 11×11, σ = 1.5, per channel, 'valid' region), as in Wang et al.
    and scikit-image's ``structural_similarity(gaussian_weights=True, use_sample_covariance=False)``."""
    g = _gaussian(window, sigma)
    stack = torch.stack([canvas, target, canvas * canvas, target * target, canvas * target])
    mu_x, mu_y, xx, yy, xy = _blur_valid(stack, g)
    sxx, syy, sxy = xx - mu_x**2, yy - mu_y**2, xy - mu_x * mu_y
    s = ((2 * mu_x * mu_y + _C1) * (2 * sxy + _C2)) / ((mu_x**2 + mu_y**2 + _C1) * (sxx + syy + _C2))
    return s.flatten(1).mean(1)

