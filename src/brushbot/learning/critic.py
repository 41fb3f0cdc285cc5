"""The critic (training only): a small CNN that scores the canvas after an action, sized like the
actor (``agent/actor.py``) for two CPU cores."""

from __future__ import annotations

import torch
from torch import nn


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
