"""The ranker: a small fully-convolutional network that re-ranks the gain map's proposals.

The closed-form map (``proposals/gain_map.py``) rates every cell × bin stroke cheaply, but a
stroke's worth is what it gains once the local rounds and the exact round have refined it, and
the map misjudges that: ranking the map's cells by their refined exact gain instead paints most of
the way to the search planner (``benchmarks/greedy_headroom.py``). Computing that for every
proposal costs ~2,000 refinements a bundle, so the ranker learns it (``learning/distill.py``).

Its score is the map's own rating, normalised to the state's best and clipped, times a learned
scale, plus a learned residual from the observation and the map; the residual's last layer starts
at zero, so an untrained ranker ranks exactly as the map does (the neutral ranker of the ablation).
"""

from __future__ import annotations

import torch
from torch import nn

from brushbot.planners.greedy.proposals.bins import BINS

#: The observation channels the ranker reads: canvas, target, step and CoordConv. A content mask
#: enters through the map, whose ratings it weights.
RANKER_CHANNELS = 9
#: The normalised map rating is clipped below at this many times the best: strokes that would make
#: the painting much worse are all equally out of contention.
PRIOR_FLOOR = -3.0


def normalised_prior(gains: torch.Tensor) -> torch.Tensor:
    """The map's ratings ``(B, BINS, g, g)`` as fractions of each state's best, in
    [:data:`PRIOR_FLOOR`, 1]: the scale of gains falls a hundredfold over a painting, the ranking
    should not."""
    best = gains.flatten(1).amax(1).clamp_min(1e-9).view(-1, 1, 1, 1)
    return (gains / best).clamp(PRIOR_FLOOR, 1.0)


class Ranker(nn.Module):
    """Observation ``(B, ≥9, 4g, 4g)`` and map ``(B, BINS, g, g)`` → a score per proposal
    ``(B, BINS, g, g)`` (higher: better once refined). ``width``: channels of the image stack."""

    def __init__(self, width: int = 48, hidden: int = 96) -> None:
        super().__init__()
        self.image = nn.Sequential(
            nn.Conv2d(RANKER_CHANNELS, width, 4, stride=2, padding=1), nn.GroupNorm(8, width), nn.LeakyReLU(0.2),
            nn.Conv2d(width, width, 4, stride=2, padding=1), nn.LeakyReLU(0.2),
        )  # (B, width, g, g): one vector per grid cell
        self.mix = nn.Sequential(
            nn.Conv2d(width + BINS, hidden, 3, padding=1), nn.LeakyReLU(0.2),
            nn.Conv2d(hidden, hidden, 3, padding=1), nn.LeakyReLU(0.2),
            nn.Conv2d(hidden, BINS, 1),
        )
        nn.init.zeros_(self.mix[-1].weight)
        nn.init.zeros_(self.mix[-1].bias)
        #: How sharply the prior alone separates proposals (10: a proposal of 0.9 × the best scores
        #: one unit below it); learned with the residual.
        self.prior_scale = nn.Parameter(torch.tensor(10.0))

    def forward(self, obs: torch.Tensor, gains: torch.Tensor) -> torch.Tensor:
        prior = normalised_prior(gains)
        features = self.image(obs[:, :RANKER_CHANNELS].contiguous())
        return self.prior_scale * prior + self.mix(torch.cat([features, prior], 1))

    def neutral(self) -> bool:
        """Whether the residual is zero: then the ranker orders proposals exactly as the map does."""
        out = self.mix[-1]
        return not bool(out.weight.any() or out.bias.any())

    @torch.no_grad()
    def make_neutral(self) -> None:
        """Zero the residual: the ablation's ranker, which shortlists the map's own best."""
        self.mix[-1].weight.zero_()
        self.mix[-1].bias.zero_()

    def parameter_count(self) -> int:
        return sum(p.numel() for p in self.parameters())
