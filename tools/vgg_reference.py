"""An independent NumPy forward pass of VGG-16 ``features[:17]``, the yardstick for the torch port.

Written against torchvision's semantics (ImageNet normalisation, zero-padded 3×3 convs, floor 2×2
max pools) in float64 from the ckpt's own HWIO kernels, sharing no code with
:mod:`brushbot.perception.vgg`. The conversion (``tools/convert_vgg.py``) writes its output into a test fixture.
"""

from __future__ import annotations

import numpy as np

MEAN = np.array([0.485, 0.456, 0.406])
STD = np.array([0.229, 0.224, 0.225])
#: ``features[:17]``: convs (name) and pools (None), in order.
ORDER = ("conv1_1", "conv1_2", None, "conv2_1", "conv2_2", None, "conv3_1", "conv3_2", "conv3_3", None)


def conv_same(x: np.ndarray, kernel: np.ndarray, bias: np.ndarray) -> np.ndarray:
    """3×3 stride-1 zero-padded cross-correlation, ``(H, W, Cin)`` → ``(H, W, Cout)``."""
    pad = np.pad(x, ((1, 1), (1, 1), (0, 0)))
    win = np.lib.stride_tricks.sliding_window_view(pad, (3, 3), axis=(0, 1))  # H, W, Cin, 3, 3
    return np.einsum("hwcij,ijco->hwo", win, kernel.astype(np.float64), optimize=True) + bias


def maxpool_floor(x: np.ndarray) -> np.ndarray:
    """2×2 stride-2 max pool; an odd last row or column is dropped."""
    h, w, c = x.shape
    x = x[: h - h % 2, : w - w % 2]
    return x.reshape(h // 2, 2, w // 2, 2, c).max(axis=(1, 3))


def forward(rgb_uint8: np.ndarray, convs: dict[str, tuple[np.ndarray, np.ndarray]]
            ) -> list[tuple[str, np.ndarray]]:
    """Each layer's output ``(H, W, C)`` (conv outputs after ReLU); ``convs``: name → (HWIO, bias)."""
    x = (rgb_uint8.astype(np.float64) / 255.0 - MEAN) / STD
    out, pool = [], 0
    for name in ORDER:
        if name is None:
            pool += 1
            x = maxpool_floor(x)
            out.append((f"pool{pool}", x))
        else:
            x = np.maximum(conv_same(x, *convs[name]), 0.0)
            out.append((name, x))
    return out
