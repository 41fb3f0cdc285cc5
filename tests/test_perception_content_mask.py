"""Content masks: shape, range, normalisation, agreement of the variants, user masks."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from PIL import Image

from brushbot.core.errors import InputError
from brushbot.core.image_io import load_image, resize_to_width
from brushbot.perception import weights_path
from brushbot.perception.content_mask import (
    bf16_is_native,
    content_mask,
    content_masks,
    load_mask_image,
    normalise,
)

EXAMPLES = Path(__file__).parents[1] / "examples"


@pytest.fixture(scope="module")
def faces() -> torch.Tensor:
    names = ("astronaut.png", "grace_hopper.jpg")
    imgs = [resize_to_width(load_image(EXAMPLES / n), 128)[:128] for n in names]
    return torch.from_numpy(np.stack(imgs)).permute(0, 3, 1, 2).contiguous()


def test_batched_masks_span_zero_to_one(faces: torch.Tensor) -> None:
    masks = content_masks(faces, precision="float32")
    assert masks.shape == (2, 1, 128, 128) and masks.dtype == torch.float32
    flat = masks.flatten(1)
    assert torch.allclose(flat.amin(1), torch.zeros(2)) and torch.allclose(flat.amax(1), torch.ones(2))
    assert float(flat.std(1).min()) > 0.05  # a real map, not a constant


def test_single_and_batched_variants_agree(faces: torch.Tensor) -> None:
    batched = content_masks(faces, precision="float32")[0, 0].numpy()
    single = content_mask(faces[0].permute(1, 2, 0).numpy(), (128, 128))
    assert single.shape == (128, 128) and single.dtype == np.float32
    np.testing.assert_allclose(single, batched, atol=1e-5)


def test_channel_order_matters(faces: torch.Tensor) -> None:
    """Feeding BGR where RGB is expected (CML's bug) must give a visibly different mask."""
    rgb = content_masks(faces, precision="float32")
    bgr = content_masks(faces.flip(1), precision="float32")
    assert float((rgb - bgr).abs().mean()) > 0.01


def test_mask_is_resized_to_any_canvas() -> None:
    rng = np.random.default_rng(0)
    image = rng.random((90, 60, 3), dtype=np.float32)
    mask = content_mask(image, (33, 47))  # aspect differs from the photo: stretched
    assert mask.shape == (33, 47)
    assert mask.min() == pytest.approx(0.0) and mask.max() == pytest.approx(1.0)


def test_normalise_per_map() -> None:
    maps = torch.tensor([[[[1.0, 3.0], [2.0, 5.0]]], [[[7.0, 7.0], [7.0, 7.0]]]])
    out = normalise(maps)
    assert torch.allclose(out[0, 0], torch.tensor([[0.0, 0.5], [0.25, 1.0]]))
    assert torch.equal(out[1], torch.ones(1, 2, 2))


@pytest.mark.skipif(not bf16_is_native(), reason="CPU without native bfloat16")
def test_bf16_masks_are_close_to_float32(faces: torch.Tensor) -> None:
    exact = content_masks(faces, precision="float32")
    fast = content_masks(faces, precision="bfloat16")
    assert float((exact - fast).abs().max()) < 0.03


def test_user_mask_luminance_and_size(tmp_path: Path) -> None:
    ramp = np.tile(np.linspace(0, 255, 64).astype(np.uint8), (32, 1))
    Image.fromarray(ramp).save(tmp_path / "m.png")
    mask = load_mask_image(tmp_path / "m.png", (16, 32))
    assert mask.shape == (16, 32) and mask.dtype == np.float32
    assert mask[:, 0].max() < 0.05 and mask[:, -1].min() > 0.95
    assert np.all(np.diff(mask[0]) >= -1e-6)
    rgb = np.zeros((8, 8, 3), np.uint8)
    rgb[..., 1] = 255  # pure green: luminance 0.587
    Image.fromarray(rgb).save(tmp_path / "g.png")
    assert load_mask_image(tmp_path / "g.png", (8, 8)) == pytest.approx(np.full((8, 8), 0.587), abs=0.01)


def test_black_user_mask_is_refused(tmp_path: Path) -> None:
    Image.fromarray(np.zeros((8, 8), np.uint8)).save(tmp_path / "black.png")
    with pytest.raises(InputError, match="all-black"):
        load_mask_image(tmp_path / "black.png", (8, 8))


def test_weights_resolver_env_override_and_missing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "x.bin").write_bytes(b"1")
    monkeypatch.setenv(weights_path.ENV_VAR, str(tmp_path))
    assert weights_path.weights_file("x.bin") == tmp_path / "x.bin"
    with pytest.raises(weights_path.MissingWeightsError, match="not found"):
        weights_path.weights_file("no-such-file.pt")
    assert weights_path.weights_file("vgg16_imagenet_l17.pt").is_file()  # falls back to the repo folder


def test_work_size_keeps_aspect_with_short_side_224() -> None:
    from brushbot.perception.content_mask import work_size

    assert work_size(128, 128) == (224, 224)
    assert work_size(321, 481) == (224, 336)
    assert work_size(1000, 500) == (448, 224)


def test_mask_does_not_depend_on_output_resolution(faces: torch.Tensor) -> None:
    """The network sees one scale; only the final resize differs between canvas sizes."""
    image = faces[0].permute(1, 2, 0).numpy()
    big = content_mask(image, (128, 128))
    small = content_mask(image, (32, 32))
    pooled = torch.nn.functional.avg_pool2d(torch.from_numpy(big)[None, None], 4)[0, 0].numpy()
    assert np.corrcoef(pooled.ravel(), small.ravel())[0, 1] > 0.98


def test_reflect_padding_keeps_the_border_dark() -> None:
    """A flat grey photo with one dark disc: zero padding lights the frame (the network reads the
    padding as an edge); reflect padding leaves it dark."""
    yy, xx = np.mgrid[:128, :128]
    image = np.full((128, 128, 3), 0.6, np.float32)
    image[(yy - 64) ** 2 + (xx - 64) ** 2 < 15**2] = 0.1
    x = torch.from_numpy(image).permute(2, 0, 1)[None]
    from brushbot.perception.content_mask import feature_mean, masks_from_features

    def frame_vs_disc(pad: int) -> float:
        m = masks_from_features(feature_mean(x, "float32", pad=pad), (128, 128))[0, 0].numpy()
        frame = np.ones((128, 128), bool)
        frame[8:-8, 8:-8] = False
        return float(m[frame].mean() / m[(yy - 64) ** 2 + (xx - 64) ** 2 < 18**2].mean())

    assert frame_vs_disc(0) > 0.1  # the artefact the padding removes (measured 0.18)
    assert frame_vs_disc(32) < 0.01  # measured ~1e-7
    shipped = content_mask(image, (128, 128))
    assert shipped[:8].mean() < 0.01 * shipped[48:80, 48:80].mean()


def test_the_shipped_padding_gives_the_features_of_any_wider_one() -> None:
    """REFLECT_PAD covers the reach of a pool3 cell's receptive field past the cell: no cell of the
    photo sees the network's zero padding, so a wider reflect pad changes nothing (a narrower one
    does: the pad is no larger than it needs to be)."""
    from brushbot.perception.content_mask import REFLECT_PAD, feature_mean

    x = torch.rand(1, 3, 96, 120, generator=torch.Generator().manual_seed(3))
    shipped = feature_mean(x, "float32")
    assert torch.allclose(shipped, feature_mean(x, "float32", pad=REFLECT_PAD + 16), rtol=0, atol=1e-5)
    assert not torch.allclose(shipped, feature_mean(x, "float32", pad=REFLECT_PAD - 8), atol=1e-3)
