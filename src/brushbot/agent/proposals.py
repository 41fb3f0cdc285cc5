"""Stroke proposals: a dense map of predicted gains over a discrete set of strokes.

The error-weighted random cell choice left the actor's head to find a good stroke from one
cell's features, and its strokes were worth less than a handful of random candidates scored
exactly. A proposal map instead predicts, for every grid cell and every one of :data:`BINS`
straight strokes centred there (:data:`ANGLES` directions × :data:`LENGTHS`), how much that stroke
would lower the loss — what the search planner finds by scoring hundreds of candidates, here one
forward pass. The actor paints the best proposals, and its DDPG-trained head refines each one
(offset, turn, length, bend). The map is a closed-form prior plus a correction that can be
trained by regression on exact gains (``learning/proposal_loss.py``).

Its ceiling (``benchmarks/bench_proposal_ceiling.py``: the exact gains of this set, top 5 per
bundle, 4 faces/val at 128², 200 strokes) is MSE 0.00313 with L2 gains and 0.00570 with cm-l1
gains, against 0.00169 / 0.00277 for the search planner. A map regressed on exact gains stayed
far from them on this CPU budget; the bundled cm-l1 keeps the map at its closed-form prior
(:class:`ProposalMap`) and learns the refinements (docs/TRAINING.md, session 5).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from brushbot.agent.cells import cell_centres, spread_top_k
from brushbot.render.cache import cached_tensors

#: Directions over half a turn: a straight stroke centred on a point and its reverse are the same.
ANGLES = 8
#: Stroke lengths as fractions of the brush's limit.
LENGTHS = (1.0, 0.6, 0.3)
BINS = ANGLES * len(LENGTHS)


def bin_turn_length(bins: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Direction (fraction of a full turn) and length fraction ``(..., 1)`` of proposal bins."""
    lengths = torch.tensor(LENGTHS, device=bins.device)
    turn = (bins // len(LENGTHS)).float() / (2 * ANGLES)
    return turn[..., None], lengths[bins % len(LENGTHS)][..., None]


def select_proposals(gains: torch.Tensor, k: int, suppress: int = 1, explore: float = 0.0,
                     generator: torch.Generator | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """The ``k`` best proposals of a map ``(B, BINS, g, g)``, one per cell, neighbours of each pick
    suppressed so a bundle spreads out: flat cells ``(B, k)`` and their bins ``(B, k)``.

    ``explore`` > 0 adds Gumbel noise to each cell's best gain, scaled by ``explore`` × the map's
    best (gains shrink as a painting fills in, so a fixed scale would swamp the late ones): the
    trainer's exploration. Painting is greedy (0).
    """
    b, _, g, _ = gains.shape
    best, arg = gains.flatten(2).max(1)  # (B, g²) per cell: its best bin
    score = best
    if explore > 0:
        u = torch.rand(score.shape, generator=generator, device=score.device).clamp(1e-9, 1 - 1e-9)
        scale = explore * best.amax(1, keepdim=True).clamp_min(1e-6)
        score = score - scale * torch.log(-torch.log(u))
    cells = spread_top_k(score, k, g, suppress)
    return cells, arg.gather(1, cells)


def proposal_actions(cells: torch.Tensor, bins: torch.Tensor, grid: int, max_length: float) -> torch.Tensor:
    """The 6-number actions ``(B, n, 6)`` of proposals: straight strokes centred on their cells."""
    centre = cell_centres(grid, str(cells.device))[cells]
    turn, length = bin_turn_length(bins)
    theta = turn * (2 * torch.pi)
    half = length * (max_length / 2)
    start = (centre - half * torch.cat([theta.cos(), theta.sin()], -1)).clamp(0.0, 1.0)
    flat = torch.full_like(turn, 0.5)
    return torch.cat([start, turn, length, flat, flat], -1)


#: Samples per line integral of the longest stroke (its length spans this many steps).
LINE_SAMPLES = 16


@cached_tensors(maxsize=8)
def line_points(grid: int, max_length: float, device: str) -> torch.Tensor:
    """Sample points ``(g²·ANGLES·LINE_SAMPLES, 2)`` in [-1, 1] (grid_sample's units): for each cell
    and direction, points along the longest stroke centred there, nearest the centre first."""
    cy, cx = torch.meshgrid(torch.arange(grid), torch.arange(grid), indexing="ij")
    centre = (torch.stack([cx, cy], -1).reshape(-1, 1, 1, 2).double() + 0.5) / grid
    theta = torch.arange(ANGLES).double() * torch.pi / ANGLES
    direction = torch.stack([theta.cos(), theta.sin()], -1).view(1, ANGLES, 1, 2)
    j = torch.arange(LINE_SAMPLES)
    s = ((j // 2).double() + 0.5) * torch.where(j % 2 == 0, 1.0, -1.0) * (max_length / LINE_SAMPLES)
    pts = centre + s.view(1, 1, -1, 1) * direction
    return (pts * 2 - 1).float().reshape(-1, 2).to(device)


def length_counts() -> list[int]:
    """How many of the nearest-first line samples each of :data:`LENGTHS` covers."""
    return [max(2, round(f * LINE_SAMPLES / 2) * 2) for f in LENGTHS]


@cached_tensors(maxsize=8)
def _averaging(device: str) -> torch.Tensor:
    """``(LINE_SAMPLES, len(LENGTHS))``: column l averages the nearest ``length_counts()[l]`` samples."""
    m = torch.zeros(LINE_SAMPLES, len(LENGTHS))
    for col, n in enumerate(length_counts()):
        m[:n, col] = 1.0 / n
    return m.to(device)


#: Channels of the closed-form features: w·Σe², w·Σy², w·y (3), w, y (3), with w the content mask
#: (1 without one), e = canvas − target, y the target.
CLOSED_FORM = 9


def closed_form_features(x: torch.Tensor) -> torch.Tensor:
    """The per-pixel quantities a stroke's weighted L2 gain is made of, from an observation
    ``(B, 9[+1], s, s)`` → ``(B, CLOSED_FORM, s, s)``."""
    canvas, target = x[:, 0:3], x[:, 3:6]
    w = x[:, 9:10] if x.shape[1] > 9 else torch.ones_like(x[:, :1])
    e2 = (canvas - target).pow(2).sum(1, keepdim=True)
    y2 = target.pow(2).sum(1, keepdim=True)
    return torch.cat([w * e2, w * y2, w * target, w, target], 1)


def closed_form_gain(m: torch.Tensor) -> torch.Tensor:
    """Weighted L2 gain per covered pixel of a hard stroke painted with the mean target colour c,
    mean(w·e²) − mean(w·(y − c)²), from line means ``(..., CLOSED_FORM)`` of
    :func:`closed_form_features`: Σ w(y − c)² = Σ w y² − 2c Σ w y + c² Σ w, c = mean(y)."""
    wy, w, y = m[..., 2:5], m[..., 5:6], m[..., 6:9]
    return m[..., 0] - m[..., 1] + (2 * y * wy - y * y * w).sum(-1)


class ProposalMap(nn.Module):
    """Observation → predicted gain of every proposal ``(B, BINS, g, g)``.

    The gain of an opaque stroke with its best colour is a function of a few sums along the
    stroke (of the error, of the target and its square, of the mask), so the map is built that
    way: per-pixel features at half the observation's resolution (a 6-px stroke's gain at 128²
    is a band's, and 4-px features measured best), their means along each proposal's line read
    by bilinear sampling (one gather for all cells, directions and lengths), and from those means:

    - a closed-form prior, the weighted L2 gain of a hard stroke with the mean colour
      (:func:`closed_form_gain`), times a learned scale per proposal — with no learning at all it
      paints 3.7 × the search planner's MSE at policy speed (``benchmarks/bench_proposal_ceiling.py``);
    - a learned correction (the reward's own loss, soft edges, borders): a small per-proposal
      network over the means of learned and closed-form features and their squares, zero at
      the start, so a new map begins at the prior.

    Without the prior, the learned map alone stayed far from exact in training (docs/TRAINING.md,
    session 5).
    """

    def __init__(self, in_ch: int, grid: int, max_length: float, features: int = 8, hidden: int = 32,
                 brush_width: float = 0.05) -> None:
        super().__init__()
        self.grid, self.max_length, self.features = grid, max_length, features
        self.channels = features + CLOSED_FORM
        if features:  # features=0: the prior alone (what a map trained with no regression weight is)
            self.pixel = nn.Sequential(nn.Conv2d(in_ch, 16, 3, padding=1), nn.LeakyReLU(0.2, inplace=True),
                                       nn.Conv2d(16, features, 3, padding=1))
            self.mix = nn.Linear(2 * self.channels, hidden)
            self.bin_bias = nn.Parameter(torch.zeros(BINS, hidden))
            self.out = nn.Linear(hidden, 1)
            nn.init.zeros_(self.out.weight)
            nn.init.zeros_(self.out.bias)
        self.prior_scale = nn.Parameter(torch.ones(BINS))
        length = torch.tensor(LENGTHS).repeat(ANGLES)
        self.register_buffer("length", length, persistent=False)
        # map units (learning/proposal_loss.GAIN_UNITS per pixel and channel) of a per-pixel gain
        # over a stroke's area: length · width of the canvas, over 3 channels
        self.register_buffer("area_units", length * max_length * brush_width * 1000.0 / 3, persistent=False)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        b = obs.shape[0]
        g = self.grid
        x = F.avg_pool2d(obs, 2)
        closed = closed_form_features(x)
        phi = torch.cat([self.pixel(x), closed], 1) if self.features else closed  # (B, f + 9, s/2, s/2)
        pts = line_points(g, self.max_length, str(obs.device))
        # grid_sample reads a plain (not channels-last, as the actor's observation is) layout
        vals = F.grid_sample(phi.contiguous(), pts.view(1, 1, -1, 2).expand(b, 1, -1, 2), align_corners=False)
        vals = vals.view(b, self.channels, g * g, ANGLES, LINE_SAMPLES)
        means = vals @ _averaging(str(obs.device))  # (B, C, g², ANGLES, nL): the nearest n samples' mean
        means = means.flatten(3).permute(0, 2, 3, 1)  # (B, g², BINS, C): bin = angle · nL + length
        gain = closed_form_gain(means[..., -CLOSED_FORM:]) * self.area_units * self.prior_scale
        if self.features:
            h = F.leaky_relu(self.mix(torch.cat([means, means * means], -1)) + self.bin_bias, 0.2)
            gain = gain + self.out(h)[..., 0] * self.length  # (B, g², BINS)
        return gain.transpose(1, 2).reshape(b, BINS, g, g)

    def learns(self) -> bool:
        """Whether the learned correction can be non-zero (it starts at exactly zero)."""
        return bool(self.features) and bool(self.out.weight.any() or self.out.bias.any())
