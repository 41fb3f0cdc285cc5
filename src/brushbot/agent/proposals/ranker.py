"""The learned ranker: which of the gain map's strokes the search planner would paint next.

The closed-form map rates every cell × bin stroke by its gain now, and ranking those exactly
paints no closer; what the search planner gains over the greedy one is *where* it chooses to
paint (``benchmarks/greedy_headroom.py``: handed the search's next strokes as picks, the greedy
planner's own rounds paint much closer). So this network learns that choice: from the
observation and the closed-form map it outputs a logit per cell × bin, trained to put the search
planner's next strokes first (``learning/imitation.py``). It adds to the map's log-gain, and
starts at exactly that (a zero output layer), so an untrained ranker ranks as the map does.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from brushbot.agent.proposals.bins import BINS

#: Floor of the map's normalised gain before its log: strokes that lower the loss by less than this
#: fraction of the map's best all rank alike.
GAIN_FLOOR = 1e-4


def log_gains(gains: torch.Tensor) -> torch.Tensor:
    """The map ``(B, BINS, g, g)`` as log-gains relative to each map's best (≤ 0)."""
    best = gains.flatten(1).amax(1).clamp_min(1e-12).view(-1, 1, 1, 1)
    return torch.log((gains / best).clamp_min(0.0) + GAIN_FLOOR)


class Ranker(nn.Module):
    """Observation ``(B, C, 4g, 4g)`` and closed-form map ``(B, BINS, g, g)`` → logits of the same shape."""

    def __init__(self, in_ch: int, width: int = 48) -> None:
        super().__init__()
        self.down = nn.Sequential(
            nn.Conv2d(in_ch, width, 4, stride=2, padding=1), nn.GroupNorm(8, width), nn.LeakyReLU(0.2),
            nn.Conv2d(width, width, 4, stride=2, padding=1), nn.LeakyReLU(0.2),
        )
        self.mix = nn.Sequential(
            nn.Conv2d(width + BINS, 64, 3, padding=1), nn.LeakyReLU(0.2),
            nn.Conv2d(64, 64, 3, padding=1), nn.LeakyReLU(0.2),
            nn.Conv2d(64, BINS, 1),
        )
        nn.init.zeros_(self.mix[-1].weight)
        nn.init.zeros_(self.mix[-1].bias)

    def acts(self) -> bool:
        """Whether it changes the map's ranking at all (not while its output layer is zero)."""
        out = self.mix[-1]
        return bool(out.weight.any() or out.bias.any())

    def forward(self, obs: torch.Tensor, gains: torch.Tensor) -> torch.Tensor:
        prior = log_gains(gains)
        feat = self.down(obs)
        if feat.shape[-1] != gains.shape[-1]:
            feat = F.adaptive_avg_pool2d(feat, gains.shape[-2:])
        return prior + self.mix(torch.cat([feat, prior], 1))
