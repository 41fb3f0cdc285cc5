"""The three MTCNN networks (Zhang et al. 2016), shaped to load facenet-pytorch's state dicts.

Inputs are RGB scaled as ``(x − 127.5) / 128`` from 0–255. The dense layers of R-Net and O-Net
read their feature maps in (W, H, C) order — the layout of the TensorFlow port these weights were
converted from — hence the permute before flattening.
"""

from __future__ import annotations

from functools import lru_cache

import torch
from torch import nn

from brushbot.perception.weights_path import weights_file


def _cl(x: torch.Tensor) -> torch.Tensor:
    """Channels-last: CPU max-pooling with ceil_mode is 3–5× faster in this layout."""
    return x.contiguous(memory_format=torch.channels_last)


def _flatten_whc(x: torch.Tensor) -> torch.Tensor:
    return x.permute(0, 3, 2, 1).reshape(x.shape[0], -1)


class PNet(nn.Module):
    """Proposal net: fully convolutional, a 12×12 window per output cell (stride 2)."""

    def __init__(self) -> None:
        super().__init__()
        self.conv1, self.prelu1 = nn.Conv2d(3, 10, 3), nn.PReLU(10)
        self.conv2, self.prelu2 = nn.Conv2d(10, 16, 3), nn.PReLU(16)
        self.conv3, self.prelu3 = nn.Conv2d(16, 32, 3), nn.PReLU(32)
        self.conv4_1 = nn.Conv2d(32, 2, 1)  # face / not-face logits
        self.conv4_2 = nn.Conv2d(32, 4, 1)  # box offsets

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``(B, 3, H, W)`` → face probability ``(B, h, w)`` and offsets ``(B, 4, h, w)``."""
        x = nn.functional.max_pool2d(self.prelu1(self.conv1(_cl(x))), 2, 2, ceil_mode=True)
        x = self.prelu3(self.conv3(self.prelu2(self.conv2(x))))
        return torch.softmax(self.conv4_1(x), dim=1)[:, 1], self.conv4_2(x)


class RNet(nn.Module):
    """Refine net on 24×24 crops."""

    def __init__(self) -> None:
        super().__init__()
        self.conv1, self.prelu1 = nn.Conv2d(3, 28, 3), nn.PReLU(28)
        self.conv2, self.prelu2 = nn.Conv2d(28, 48, 3), nn.PReLU(48)
        self.conv3, self.prelu3 = nn.Conv2d(48, 64, 2), nn.PReLU(64)
        self.dense4, self.prelu4 = nn.Linear(576, 128), nn.PReLU(128)
        self.dense5_1 = nn.Linear(128, 2)
        self.dense5_2 = nn.Linear(128, 4)

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``(N, 3, 24, 24)`` → face probability ``(N,)`` and offsets ``(N, 4)``."""
        x = nn.functional.max_pool2d(self.prelu1(self.conv1(_cl(x))), 3, 2, ceil_mode=True)
        x = nn.functional.max_pool2d(self.prelu2(self.conv2(x)), 3, 2, ceil_mode=True)
        x = self.prelu4(self.dense4(_flatten_whc(self.prelu3(self.conv3(x)))))
        return torch.softmax(self.dense5_1(x), dim=1)[:, 1], self.dense5_2(x)


class ONet(nn.Module):
    """Output net on 48×48 crops: final probability, box offsets and five landmarks."""

    def __init__(self) -> None:
        super().__init__()
        self.conv1, self.prelu1 = nn.Conv2d(3, 32, 3), nn.PReLU(32)
        self.conv2, self.prelu2 = nn.Conv2d(32, 64, 3), nn.PReLU(64)
        self.conv3, self.prelu3 = nn.Conv2d(64, 64, 3), nn.PReLU(64)
        self.conv4, self.prelu4 = nn.Conv2d(64, 128, 2), nn.PReLU(128)
        self.dense5, self.prelu5 = nn.Linear(1152, 256), nn.PReLU(256)
        self.dense6_1 = nn.Linear(256, 2)
        self.dense6_2 = nn.Linear(256, 4)
        self.dense6_3 = nn.Linear(256, 10)  # landmarks: 5 x then 5 y, relative to the box

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """``(N, 3, 48, 48)`` → probability ``(N,)``, offsets ``(N, 4)``, landmarks ``(N, 10)``."""
        pool = nn.functional.max_pool2d
        x = pool(self.prelu1(self.conv1(_cl(x))), 3, 2, ceil_mode=True)
        x = pool(self.prelu2(self.conv2(x)), 3, 2, ceil_mode=True)
        x = pool(self.prelu3(self.conv3(x)), 2, 2, ceil_mode=True)
        x = self.prelu5(self.dense5(_flatten_whc(self.prelu4(self.conv4(x)))))
        return torch.softmax(self.dense6_1(x), dim=1)[:, 1], self.dense6_2(x), self.dense6_3(x)


def _load(net: nn.Module, name: str) -> nn.Module:
    state = torch.load(weights_file(f"mtcnn/{name}.pt"), map_location="cpu", weights_only=True)
    net.load_state_dict(state, strict=True)
    return net.eval().requires_grad_(False).to(memory_format=torch.channels_last)


@lru_cache(maxsize=2)
def load_mtcnn_nets(device: str = "cpu") -> tuple[PNet, RNet, ONet]:
    """The three networks with their bundled weights, frozen, cached per device."""
    nets = (_load(PNet(), "pnet"), _load(RNet(), "rnet"), _load(ONet(), "onet"))
    return tuple(n.to(device) for n in nets)  # type: ignore[return-value]
