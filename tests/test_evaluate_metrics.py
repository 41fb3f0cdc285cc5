"""Metric functions against independent references (scikit-image, closed forms)."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from skimage.metrics import peak_signal_noise_ratio, structural_similarity

from brushbot.evaluate.feature_distance import frechet_distance
from brushbot.evaluate.metrics import mse, psnr, ssim, weighted_mse


@pytest.fixture
def pair() -> tuple[torch.Tensor, torch.Tensor]:
    g = torch.Generator().manual_seed(0)
    target = torch.rand(3, 3, 32, 40, generator=g, dtype=torch.float64)
    canvas = (target + 0.2 * torch.randn(3, 3, 32, 40, generator=g, dtype=torch.float64)).clamp(0, 1)
    canvas[2] = 1.0  # a blank white canvas
    return canvas, target


def test_mse_and_psnr_match_scikit_image(pair: tuple[torch.Tensor, torch.Tensor]) -> None:
    canvas, target = pair
    for i in range(3):
        c, t = canvas[i].numpy(), target[i].numpy()
        assert float(mse(canvas, target)[i]) == pytest.approx(np.mean((c - t) ** 2))
        assert float(psnr(canvas, target)[i]) == pytest.approx(peak_signal_noise_ratio(t, c, data_range=1.0))


def test_ssim_matches_scikit_image(pair: tuple[torch.Tensor, torch.Tensor]) -> None:
    canvas, target = pair
    ours = ssim(canvas, target)
    for i in range(3):
        ref = structural_similarity(target[i].permute(1, 2, 0).numpy(), canvas[i].permute(1, 2, 0).numpy(),
                                    channel_axis=2, data_range=1.0, gaussian_weights=True, sigma=1.5,
                                    use_sample_covariance=False)
        assert float(ours[i]) == pytest.approx(ref, abs=2e-3)
    assert torch.allclose(ssim(target, target), torch.ones(3, dtype=torch.float64))


def test_weighted_mse_weights_pixels(pair: tuple[torch.Tensor, torch.Tensor]) -> None:
    canvas, target = pair
    ones = torch.ones(3, 1, 32, 40, dtype=torch.float64)
    assert torch.allclose(weighted_mse(canvas, target, ones), mse(canvas, target))
    target = torch.zeros(1, 3, 4, 4, dtype=torch.float64)
    canvas = target.clone()
    canvas[..., :, :2] = 1.0  # error only in the left half
    left = torch.zeros(1, 1, 4, 4, dtype=torch.float64)
    left[..., :2] = 1.0
    assert float(weighted_mse(canvas, target, left)) == pytest.approx(1.0)
    assert float(weighted_mse(canvas, target, 1.0 - left)) == pytest.approx(0.0)
    assert float(weighted_mse(canvas, target, 2.0 * left)) == pytest.approx(1.0)  # scale-free


def test_frechet_distance_zero_for_same_and_grows_with_shift() -> None:
    rng = np.random.default_rng(0)
    a = rng.normal(size=(400, 8))
    assert frechet_distance(a, a) == pytest.approx(0.0, abs=1e-6)
    b = rng.normal(size=(400, 8))
    near, far = frechet_distance(a, b), frechet_distance(a, b + 2.0)
    assert near < 0.5 and far == pytest.approx(near + 8 * 4.0, rel=0.1)


def test_frechet_distance_matches_the_closed_form_for_diagonal_gaussians() -> None:
    from scipy import linalg

    rng = np.random.default_rng(2)
    a = rng.normal(size=(300, 5)) * [1, 2, 3, 1, 1]
    b = rng.normal(size=(300, 5)) * [2, 1, 1, 1, 3] + 1.0
    ca, cb = np.cov(a, rowvar=False), np.cov(b, rowvar=False)
    ref = ((a.mean(0) - b.mean(0)) ** 2).sum() + np.trace(ca + cb - 2 * np.real(linalg.sqrtm(ca @ cb)))
    assert frechet_distance(a, b) == pytest.approx(ref, rel=1e-6)
