"""Content masks: where a photo's recognisable content is, as a weight map in [0, 1].

The paper's mask: the target through VGG-16 ``features[:17]`` (pool3), averaged over channels,
min–max normalised, resized to the canvas. The network sees every image at one scale (shorter
side 224 px, see :data:`WORK_SHORT_SIDE`), so the single-image and the batched variant agree and a
mask does not change with the canvas resolution it is resized to.
Masks are normalised *after* resizing, so every mask spans exactly [0, 1]; a degenerate constant
feature map becomes all ones, which turns a content-masked loss into the plain loss. (A flat photo
is not such a case: the network's zero padding makes its borders light up.)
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
#: The network sees every image with its shorter side at VGG-16's training scale (224 px), whatever
#: the canvas size: a 128² face canvas is upsampled to 224² (28² pool3 cells, as in the paper's
#: VGG input) rather than giving a blocky 16² map. Measured on 195 faces/val crops: the mask at the
#: five MTCNN landmarks is 1.13× its image mean at 224 px, 1.10× at 128 px — a weak face focus
#: either way with these edge-tuned weights (see weights/vgg16_l17.md).
WORK_SHORT_SIDE = 224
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


def work_size(height: int, width: int, short_side: int = WORK_SHORT_SIDE) -> tuple[int, int]:
    """The (H, W) the network sees for an image of this size: shorter side = ``short_side``."""
    scale = short_side / min(height, width)
    return max(short_side, round(height * scale)), max(short_side, round(width * scale))


@torch.no_grad()
def feature_mean(images: torch.Tensor, precision: Precision = "auto",
                 short_side: int = WORK_SHORT_SIDE) -> torch.Tensor:
    """Channel mean of pool3 features at the working scale: ``(B, 3, H, W)`` RGB [0, 1] → ``(B, 1, h, w)``.

    Small enough (28² for a square) to cache per training image and upsample when needed.
    """
    if images.ndim != 4 or images.shape[1] != 3:
        raise ValueError(f"expected (B, 3, H, W) images, got {tuple(images.shape)}")
    net = load_vgg(str(images.device))
    h, w = images.shape[-2:]
    x = images.float()
    wh, ww = work_size(h, w, short_side)
    if (wh, ww) != (h, w):
        x = F.interpolate(x, size=(wh, ww), mode="bilinear", align_corners=False, antialias=wh < h)
    x = x.clamp(0.0, 1.0).contiguous(memory_format=torch.channels_last)
    if use_bf16(precision, images.device):
        with torch.autocast(images.device.type, dtype=torch.bfloat16):
            feats = net(x)
    else:
        feats = net(x)
    return feats.float().mean(dim=1, keepdim=True)


def masks_from_features(means: torch.Tensor, size: tuple[int, int]) -> torch.Tensor:
    """Feature means ``(B, 1, h, w)`` → masks ``(B, 1, *size)`` in [0, 1] (resize, then min–max)."""
    up = F.interpolate(means, size=tuple(size), mode="bilinear", align_corners=False)
    return normalise(up)


@torch.no_grad()
def content_masks(images: torch.Tensor, precision: Precision = "auto",
                  short_side: int = WORK_SHORT_SIDE) -> torch.Tensor:
    """Batched masks for training: ``(B, 3, H, W)`` RGB in [0, 1] → ``(B, 1, H, W)`` float32 in [0, 1].

    ``precision="auto"`` uses bfloat16 where the CPU has it natively (masks within 0.01 of float32,
    ~4× faster); pass ``"float32"`` for the exact port. Masks depend only on the target: compute
    them once per image (or cache :func:`feature_mean`), not once per step. ``short_side=128``
    is ~3× cheaper for 128² canvases, at the cost of a blockier, edge-like mask.
    """
    means = feature_mean(images, precision, short_side)
    return masks_from_features(means, (int(images.shape[-2]), int(images.shape[-1])))


def content_mask(image: np.ndarray, size: tuple[int, int], precision: Precision = "float32",
                 short_side: int = WORK_SHORT_SIDE) -> np.ndarray:
    """The mask of one photo: ``(H, W, 3)`` float RGB in [0, 1] → ``(size[0], size[1])`` float32."""
    if image.ndim != 3 or image.shape[2] != 3:
        raise ValueError(f"expected an (H, W, 3) RGB image, got shape {image.shape}")
    x = torch.from_numpy(np.ascontiguousarray(image, dtype=np.float32)).permute(2, 0, 1)[None]
    return masks_from_features(feature_mean(x, precision, short_side), size)[0, 0].numpy()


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
