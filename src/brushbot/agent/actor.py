"""The actor: a small convolutional network sized for two CPU cores, over a placement strategy.

LearningToPaint used ResNet-18s at 128²; here actor and critic (``learning/critic.py``) see a 64²
observation and have well under 1 M parameters, which keeps a training update at a few tens of
milliseconds on a laptop CPU while still seeing each stroke (3 px wide at 64²).

Where to paint is the hard part to learn from scratch on a CPU budget (a plain CNN regressor
first learns one fixed set of strokes for every canvas). So the actor is structured: a placement
(``agent/placement/``) picks each stroke's grid cell and base stroke, and the network's head
learns, from the features at that cell and of the whole picture, six numbers in [0, 1] that the
placement turns into the stroke's action (start, direction, length, bend, shift): where a
stroke's position gets decided is the placement's ``pick`` and ``place``.
"""

from __future__ import annotations

import copy

import torch
import torch.nn.functional as F
from torch import nn

from brushbot.agent.placement import make_placement
from brushbot.planners.cells import GRID
from brushbot.planners.greedy.exact import ChosenStrokes
from brushbot.planners.placement import as_placed
from brushbot.render.cache import cached_tensors


def coord_channels(batch: int, size: int, device: torch.device | str = "cpu") -> torch.Tensor:
    """CoordConv x/y channels in [0, 1] ``(batch, 2, size, size)``."""
    r = torch.linspace(0.0, 1.0, size, device=device)
    yy, xx = torch.meshgrid(r, r, indexing="ij")
    return torch.stack([xx, yy]).expand(batch, 2, size, size)


@cached_tensors(maxsize=8)
def _window_table(grid: int, device: str) -> torch.Tensor:
    """``(g², 9)`` flat indices, in the zero-padded ``(g + 2)²`` grid, of each cell's 3×3
    neighbourhood (row-major, as ``F.unfold`` orders a window)."""
    cy, cx = torch.meshgrid(torch.arange(grid), torch.arange(grid), indexing="ij")
    off = torch.arange(3)
    idx = (cy.reshape(-1, 1, 1) + off.view(3, 1)) * (grid + 2) + cx.reshape(-1, 1, 1) + off.view(1, 3)
    return idx.reshape(grid * grid, 9).to(device)


def neighbourhoods(feat: torch.Tensor, cells: torch.Tensor) -> torch.Tensor:
    """The 3×3 feature neighbourhood of each chosen cell, zero-padded at the border:
    ``(B, C, g, g)``, ``(B, k)`` → ``(B, k, C·9)`` in ``F.unfold``'s order (channel-major), by one
    gather instead of unfolding the whole grid."""
    b, c, g, _ = feat.shape
    k = cells.shape[1]
    padded = F.pad(feat, (1, 1, 1, 1)).reshape(b, c, (g + 2) ** 2)
    idx = _window_table(g, str(feat.device))[cells]  # (B, k, 9)
    vals = padded.gather(2, idx.reshape(b, 1, k * 9).expand(b, c, k * 9))  # (B, C, k·9)
    return vals.view(b, c, k, 9).permute(0, 2, 1, 3).reshape(b, k, c * 9)


@cached_tensors(maxsize=8)
def _slots(trained: int, k: int, device: str) -> torch.Tensor:
    """``(k, trained)``: each stroke of a bundle of ``k``'s one-hot slot number, a head input; in a
    bundle of another size than the trained one, the slot of the same rank fraction."""
    return torch.eye(trained, device=device)[torch.arange(k) * trained // k]


class Actor(nn.Module):
    """Observation (canvas, target, step, coords[, mask]: 9–10 × 64²) → ``strokes × 6`` in [0, 1].

    ``placement`` names the strategy (``agent/placement/``); ``max_length`` (canvas units) is the
    brush's longest stroke.
    """

    def __init__(self, strokes: int = 5, width: int = 16, obs_size: int = 64, in_ch: int = 9,
                 placement: str = "refined", max_length: float = 0.5) -> None:
        super().__init__()
        self.strokes, self.obs_size, self.in_ch, self.max_length = strokes, obs_size, in_ch, max_length
        self.placement = make_placement(placement, GRID, max_length)
        self.local = nn.Sequential(
            nn.Conv2d(in_ch, width, 4, stride=2, padding=1), nn.GroupNorm(8, width), nn.LeakyReLU(0.2, inplace=True),
            nn.Conv2d(width, width * 2, 4, stride=2, padding=1), nn.GroupNorm(8, width * 2),
            nn.LeakyReLU(0.2, inplace=True),
            nn.Conv2d(width * 2, width * 2, 3, padding=1), nn.LeakyReLU(0.2, inplace=True),
        )  # (B, 2w, obs/4, obs/4): one feature vector per grid cell at 64²
        self.context = nn.Sequential(
            nn.Conv2d(width * 2, width * 4, 4, stride=2, padding=1), nn.LeakyReLU(0.2, inplace=True),
            nn.Conv2d(width * 4, width * 8, 4, stride=2, padding=1), nn.LeakyReLU(0.2, inplace=True),
            nn.AdaptiveAvgPool2d(1), nn.Flatten(), nn.Linear(width * 8, 128), nn.LeakyReLU(0.2, inplace=True),
        )
        self.head = nn.Sequential(nn.Linear(width * 2 * 9 + 128 + strokes + self.placement.head_inputs, 192),
                                  nn.LeakyReLU(0.2, inplace=True), nn.Linear(192, 6))
        if self.placement.neutral_start:  # start as placed: a random head only spoils the strokes
            nn.init.zeros_(self.head[2].weight)
            nn.init.zeros_(self.head[2].bias)
        self.to(memory_format=torch.channels_last)

    def _features(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The ``local`` and ``context`` stacks, layer by layer as functions of their parameters:
        the same arithmetic as calling the modules, without ~20 module dispatches per step, which
        at one painting of 64² are a tenth of the actor's time (measured)."""
        c0, n0, _, c1, n1, _, c2, _ = self.local
        x = F.leaky_relu_(F.group_norm(F.conv2d(x, c0.weight, c0.bias, 2, 1), n0.num_groups, n0.weight, n0.bias,
                                       n0.eps), 0.2)
        x = F.leaky_relu_(F.group_norm(F.conv2d(x, c1.weight, c1.bias, 2, 1), n1.num_groups, n1.weight, n1.bias,
                                       n1.eps), 0.2)
        feat = F.leaky_relu_(F.conv2d(x, c2.weight, c2.bias, 1, 1), 0.2)
        d0, _, d1, _, _, _, lin, _ = self.context
        y = F.leaky_relu_(F.conv2d(feat, d0.weight, d0.bias, 2, 1), 0.2)
        y = F.leaky_relu_(F.conv2d(y, d1.weight, d1.bias, 2, 1), 0.2)
        return feat, F.leaky_relu_(F.linear(y.mean((2, 3)), lin.weight, lin.bias), 0.2)

    def head_acts(self) -> bool:
        """Whether the head's output depends on what it sees: not while its output layer is zero
        (a refined head starts so, and a run that did not improve on its start keeps it)."""
        out = self.head[2]
        return bool(out.weight.any() or out.bias.any())

    def neutral_now(self) -> bool:
        """Whether the head is skipped (painting, no gradients): a neutral head outputs 0.5
        whatever it sees."""
        return not torch.is_grad_enabled() and not self.head_acts()

    def reads_observation(self, view) -> bool:
        """Whether :meth:`act` reads the observation's pixels given the placement's paint-time
        ``view`` (if not, a rollout need not refresh it: the same strokes, less work)."""
        return not self.neutral_now() or self.placement.reads_observation(view)

    def forward(self, obs: torch.Tensor, with_logits: bool = False, generator: torch.Generator | None = None,
                sharpness: float | torch.Tensor | None = None, explore: float | torch.Tensor = 0.0,
                strokes: int | None = None):
        """Actions ``(B, k, 6)`` from the observation alone (training); with ``with_logits`` also the
        head's pre-sigmoid outputs, which the trainer keeps small so the sigmoids do not saturate."""
        action, logits, _ = self.act(obs, None, generator=generator, sharpness=sharpness, explore=explore,
                                     strokes=strokes)
        return (action, logits) if with_logits else action

    def act(self, obs: torch.Tensor, view=None, *, generator: torch.Generator | None = None,
            sharpness: float | torch.Tensor | None = None, explore: float | torch.Tensor = 0.0,
            strokes: int | None = None) -> tuple[torch.Tensor, torch.Tensor, ChosenStrokes | None]:
        """Actions ``(B, k, 6)``, the head's logits, and — when the head is neutral and the
        placement's exact round chose them — the chosen strokes with their coverage (else None),
        for a painting the placement sees through ``view`` (:meth:`Placement.view`; None: the
        observation alone).

        ``sharpness`` overrides a placement's trained cell-choice sharpness, ``explore`` is the
        scale of the noise on its choice in training; ``strokes`` paints a bundle of another size
        than the trained one (a paint-time setting); the head is told each stroke's rank as the
        trained slot of the same rank fraction."""
        b = obs.shape[0]
        k = self.strokes if strokes is None else strokes
        g = obs.shape[-1] // 4
        if g != GRID:
            raise ValueError(f"observation size {self.obs_size} gives a {g}² feature grid, expected {GRID}²")
        if self.neutral_now():  # the placement's strokes as they are
            return as_placed(self.placement, obs, k, view, generator=generator, sharpness=sharpness, explore=explore)
        picks = self.placement.pick(obs, k, view, generator=generator, sharpness=sharpness, explore=explore,
                                    neutral=False)
        h1, _, h2 = self.head
        feat, ctx = self._features(obs.contiguous(memory_format=torch.channels_last))  # channels-last: faster
        local = neighbourhoods(feat, picks.cells)  # (B, k, 2w·9)
        slot = _slots(self.strokes, k, str(obs.device)).expand(b, k, self.strokes)
        hidden = F.leaky_relu_(F.linear(torch.cat([local, ctx[:, None].expand(b, k, -1), slot, *picks.head_inputs], -1),
                                        h1.weight, h1.bias), 0.2)
        logits = F.linear(hidden, h2.weight, h2.bias)
        return self.placement.place(torch.sigmoid(logits), picks, obs), logits, None


def neutral_actor(actor: Actor) -> Actor:
    """A copy of ``actor`` whose head outputs 0.5 whatever it sees (its output layer zeroed) and
    whose ranker, if its placement has one, ranks as the map does: the strokes its placement
    makes with nothing learned deciding them (the ablation of the model cards and studies)."""
    out = copy.deepcopy(actor)
    with torch.no_grad():
        out.head[2].weight.zero_()
        out.head[2].bias.zero_()
    ranker = getattr(out.placement, "ranker", None)
    if ranker is not None:
        ranker.make_neutral()
    return out
