"""Content masks: where a photo's recognisable content is, as a weight map in [0, 1].

The paper's mask: the target through ImageNet VGG-16 ``features[:17]`` (pool3), averaged over
channels, min–max normalised, resized to the canvas. One mask everywhere: painting, training,
evaluation, ``brushbot mask`` and the search planner all call this module, and the network always
sees the photo with its shorter side at 224 px (VGG-16's training scale; 28² pool3 cells for a
square), so a mask does not depend on the canvas it is resized to.

Border: the network zero-pads every conv, and a zero (after ImageNet normalisation: mid-grey)
frame around the photo reads as a strong edge, lighting up the image border. The photo is therefore
reflect-padded by :data:`REFLECT_PAD` px before the network and the padded cells are cut from the
feature map (``benchmarks/bench_mask_focus.py`` measures the border with and without).
Masks are normalised *after* resizing, so every mask spans exactly [0, 1]; a constant feature map
becomes all ones, which turns a content-masked loss into the plain loss.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import cv2
import numpy as np
import torch
import torch.nn.functional as F

from brushbot.core.errors import InputError
from brushbot.core.image_io import load_image
from brushbot.perception.vgg import load_vgg

Precision = Literal["float32", "bfloat16", "auto"]
#: The shorter side the network sees, whatever the canvas size.
WORK_SHORT_SIDE = 224
#: Reflect padding (px at the working scale) against the border artefact: a multiple of pool3's
#: stride that covers how far a pool3 cell's receptive field (44 px) reaches past the cell (18 px),
#: so no cell of the photo sees the network's own zero padding and any larger pad gives the same
#: features (32 px: identical, 1.2x the convolutions' work).
REFLECT_PAD = 24
POOL3_STRIDE = 8
_EPS = 1e-12


def bf16_is_native() -> bool:
    """Whether this CPU runs bfloat16 convolutions natively (AMX / AVX512-BF16): then ~4× faster."""
    try:
        return bool(torch.backends.mkldnn.is_available() and torch.ops.mkldnn._is_mkldnn_bf16_supported())
    except (AttributeError, RuntimeError):
        return False


def use_bf16(precision: Precision, device: torch.device) -> bool:
    if precision == "auto":
        return device.type == "cpu" and bf16_is_native()
    return precision == "bfloat16"


def normalise(maps: torch.Tensor) -> torch.Tensor:
    """Per-map min–max to [0, 1] over the last two dims; a constant map becomes all ones."""
    lo = maps.amin(dim=(-2, -1), keepdim=True)
    hi = maps.amax(dim=(-2, -1), keepdim=True)
    span = hi - lo
    return torch.where(span > _EPS, (maps - lo) / span.clamp_min(_EPS), torch.ones_like(maps))


def work_size(height: int, width: int) -> tuple[int, int]:
    """The (H, W) the network sees for an image of this size: shorter side = :data:`WORK_SHORT_SIDE`."""
    scale = WORK_SHORT_SIDE / min(height, width)
    return max(WORK_SHORT_SIDE, round(height * scale)), max(WORK_SHORT_SIDE, round(width * scale))


@torch.no_grad()
def feature_mean(images: torch.Tensor, precision: Precision = "auto", pad: int = REFLECT_PAD) -> torch.Tensor:
    """Channel mean of pool3 features at the working scale: ``(B, 3, H, W)`` RGB [0, 1] → ``(B, 1, h, w)``.

    Small enough (28² for a square) to cache per training image and upsample when needed. ``pad``
    is for measuring the border artefact; everything else uses the default.
    """
    if images.ndim != 4 or images.shape[1] != 3:
        raise ValueError(f"expected (B, 3, H, W) images, got {tuple(images.shape)}")
    net = load_vgg(str(images.device))
    h, w = images.shape[-2:]
    x = images.float()
    wh, ww = work_size(h, w)
    if (wh, ww) != (h, w):
        x = F.interpolate(x, size=(wh, ww), mode="bilinear", align_corners=False, antialias=wh < h)
    x = x.clamp(0.0, 1.0)
    if pad:
        x = F.pad(x, (pad, pad, pad, pad), mode="reflect")
    x = x.contiguous(memory_format=torch.channels_last)
    if use_bf16(precision, images.device):
        with torch.autocast(images.device.type, dtype=torch.bfloat16):
            feats = net(x)
    else:
        feats = net(x)
    means = feats.float().mean(dim=1, keepdim=True)
    if pad:
        cut = pad // POOL3_STRIDE
        means = means[..., cut : cut + wh // POOL3_STRIDE, cut : cut + ww // POOL3_STRIDE]
    return means


def masks_from_features(means: torch.Tensor, size: tuple[int, int]) -> torch.Tensor:
    """Feature means ``(B, 1, h, w)`` → masks ``(B, 1, *size)`` in [0, 1] (resize, then min–max)."""
    up = F.interpolate(means, size=tuple(size), mode="bilinear", align_corners=False)
    return normalise(up)


@torch.no_grad()
def content_masks(images: torch.Tensor, precision: Precision = "auto") -> torch.Tensor:
    """Batched masks: ``(B, 3, H, W)`` RGB in [0, 1] → ``(B, 1, H, W)`` float32 in [0, 1].

    ``precision="auto"`` uses bfloat16 where the CPU has it natively (~4× faster); pass
    ``"float32"`` for the exact port. Masks depend only on the target: compute them once per image
    (or cache :func:`feature_mean`, see ``mask_cache``), not once per step.
    """
    means = feature_mean(images, precision)
    return masks_from_features(means, (int(images.shape[-2]), int(images.shape[-1])))


def content_mask(image: np.ndarray, size: tuple[int, int], precision: Precision = "float32") -> np.ndarray:
    """The mask of one photo: ``(H, W, 3)`` float RGB in [0, 1] → ``(size[0], size[1])`` float32."""
    if image.ndim != 3 or image.shape[2] != 3:
        raise ValueError(f"expected an (H, W, 3) RGB image, got shape {image.shape}")
    x = torch.from_numpy(np.ascontiguousarray(image, dtype=np.float32)).permute(2, 0, 1)[None]
    return masks_from_features(feature_mean(x, precision), size)[0, 0].numpy()


def load_mask_image(path: str | Path, size: tuple[int, int]) -> np.ndarray:
    """A user-painted mask (white = important) as float32 ``size`` in [0, 1].

    Colour images are reduced to luminance. Values are kept as drawn (not re-normalised), so a
    user can say "this region matters half as much"; an all-black mask is refused because it would
    make a content-masked loss zero everywhere.
    """
    rgb = load_image(path)
    gray = rgb @ np.array([0.299, 0.587, 0.114], dtype=np.float32)
    h, w = size
    interp = cv2.INTER_AREA if h * w < gray.size else cv2.INTER_LINEAR
    out = np.clip(cv2.resize(gray, (w, h), interpolation=interp), 0.0, 1.0).astype(np.float32)
    if float(out.max()) <= 1.0 / 255.0:
        raise InputError(f"{path} is an all-black mask: nothing would count as content")
    return out
