"""A Fréchet feature distance (FID-style) on an offline ImageNet backbone.

FID proper uses Inception-v3 ImageNet features, which are not available offline here; this uses
torchvision's ImageNet MobileNetV2 (pooled 1280-d features, images resized to 224²) in the same
formula. Numbers rank paintings against their targets but are **not comparable with published
FID**, and with fewer images than 1280 the covariances are singular, so small runs are noisy.
"""

from __future__ import annotations

import numpy as np
import torch

from brushbot.perception.mobilenet_v2 import load_mobilenet_v2

LABEL = "MobileNetV2-ImageNet Fréchet distance (FID-style, not comparable with published FID)"


@torch.no_grad()
def features(images: torch.Tensor, batch: int = 64) -> np.ndarray:
    """``(B, 3, H, W)`` RGB [0, 1] → ``(B, 1280)`` float64 pooled ImageNet features."""
    net = load_mobilenet_v2(str(images.device))
    out = [net.embed(images[lo : lo + batch]).double().cpu() for lo in range(0, len(images), batch)]
    return torch.cat(out).numpy() if out else np.zeros((0, 1280))


def _sqrt_psd(m: np.ndarray) -> np.ndarray:
    w, v = np.linalg.eigh((m + m.T) / 2.0)
    return (v * np.sqrt(np.clip(w, 0.0, None))) @ v.T


def frechet_distance(a: np.ndarray, b: np.ndarray) -> float:
    """‖μa − μb‖² + tr(Σa + Σb − 2(ΣaΣb)^½) between two feature sets ``(N, D)``.

    tr((ΣaΣb)^½) is computed as the sum of square roots of the eigenvalues of the symmetric
    Σa^½ Σb Σa^½ (same spectrum), which stays exact and fast when the covariances are singular
    (fewer images than feature dimensions — the score is then noisy: report the image count).
    """
    if len(a) < 2 or len(b) < 2:
        return float("nan")
    mu_a, mu_b = a.mean(0), b.mean(0)
    cov_a, cov_b = np.atleast_2d(np.cov(a, rowvar=False)), np.atleast_2d(np.cov(b, rowvar=False))
    root_a = _sqrt_psd(cov_a)
    eig = np.linalg.eigvalsh(root_a @ cov_b @ root_a)
    tr_covmean = float(np.sqrt(np.clip(eig, 0.0, None)).sum())
    return float(((mu_a - mu_b) ** 2).sum() + np.trace(cov_a) + np.trace(cov_b) - 2.0 * tr_covmean)
