"""Actor and critic: small convolutional networks sized for two CPU cores.

LearningToPaint used ResNet-18s at 128²; here both networks see a 64² observation and have about
0.5 M parameters, which keeps a training update at a few tens of milliseconds on a laptop CPU
while still seeing each stroke (3 px wide at 64²).
"""

from __future__ import annotations

import torch
from torch import nn


def coord_channels(batch: int, size: int, device: torch.device | str = "cpu") -> torch.Tensor:
    """CoordConv x/y channels in [0, 1] ``(batch, 2, size, size)``."""
    r = torch.linspace(0.0, 1.0, size, device=device)
    yy, xx = torch.meshgrid(r, r, indexing="ij")
    return torch.stack([xx, yy]).expand(batch, 2, size, size)


def _trunk(in_ch: int, width: int, norm: bool) -> nn.Sequential:
    layers: list[nn.Module] = []
    ch = in_ch
    for mult in (1, 2, 4, 8):
        out = width * mult
        layers.append(nn.Conv2d(ch, out, 4, stride=2, padding=1))
        if norm:
            layers.append(nn.GroupNorm(8, out))
        layers.append(nn.LeakyReLU(0.2, inplace=True))
        ch = out
    return nn.Sequential(*layers)


class Actor(nn.Module):
    """Observation (canvas, target, step, coords: 9 × 64²) → ``strokes × 6`` numbers in [0, 1]."""

    def __init__(self, strokes: int = 5, width: int = 16, obs_size: int = 64, in_ch: int = 9) -> None:
        super().__init__()
        self.strokes, self.obs_size = strokes, obs_size
        self.trunk = _trunk(in_ch, width, norm=True)
        feat = width * 8 * (obs_size // 16) ** 2
        self.head = nn.Sequential(nn.Flatten(), nn.Linear(feat, 256), nn.LeakyReLU(0.2, inplace=True),
                                  nn.Linear(256, strokes * 6))

        self.to(memory_format=torch.channels_last)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        obs = obs.contiguous(memory_format=torch.channels_last)  # ~1.6× faster convs on CPU
        out = torch.sigmoid(self.head(self.trunk(obs)))
        return out.view(obs.shape[0], self.strokes, 6)


class Critic(nn.Module):
    """(canvas before, canvas after, target, step, coords: 12 × 64²) → value of what follows.

    As in LearningToPaint the critic scores the state after the action; the immediate reward is
    added outside, computed exactly through the renderer.
    """

    def __init__(self, width: int = 16, obs_size: int = 64, in_ch: int = 12) -> None:
        super().__init__()
        self.trunk = _trunk(in_ch, width, norm=False)
        feat = width * 8 * (obs_size // 16) ** 2
        self.head = nn.Sequential(nn.Flatten(), nn.Linear(feat, 256), nn.LeakyReLU(0.2, inplace=True),
                                  nn.Linear(256, 1))

        self.to(memory_format=torch.channels_last)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = x.contiguous(memory_format=torch.channels_last)
        return self.head(self.trunk(x)).squeeze(-1)
