"""The actor: a small convolutional network sized for two CPU cores, and its structured choice of
where each stroke starts.

LearningToPaint used ResNet-18s at 128²; here actor and critic (``learning/critic.py``) see a 64²
observation and have well under 1 M parameters, which keeps a training update at a few tens of
milliseconds on a laptop CPU while still seeing each stroke (3 px wide at 64²).
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

from brushbot.agent.actions import chord_on_paper
from brushbot.agent.cells import cell_centres, spread_top_k
from brushbot.agent.exact import ChosenStrokes
from brushbot.agent.proposals import (
    ANGLES,
    HEAD_BINS,
    CanvasFeatures,
    ProposalMap,
    bin_turn_length,
    head_bins,
    select_proposals,
)
from brushbot.perception.structure import isophote_angles
from brushbot.render.cache import cached_tensors


def coord_channels(batch: int, size: int, device: torch.device | str = "cpu") -> torch.Tensor:
    """CoordConv x/y channels in [0, 1] ``(batch, 2, size, size)``."""
    r = torch.linspace(0.0, 1.0, size, device=device)
    yy, xx = torch.meshgrid(r, r, indexing="ij")
    return torch.stack([xx, yy]).expand(batch, 2, size, size)


#: The actor picks stroke locations on a grid of this many cells per side (4 px cells at 64²).
GRID = 16
#: A chosen cell suppresses its neighbours within this many cells, so a bundle spreads out.
SUPPRESS = 1
#: How far (in cells) the learned offset can move a stroke's point (its start, or its middle when
#: centred) from its cell's centre.
REACH_CELLS = 3.0
#: How the actor's numbers place a stroke. "absolute": the learned point is the stroke's start and
#: the direction number a direction on the canvas. "centred": the point is the stroke's middle.
#: "structure": centred, and the direction number a turn away from the target's isophote there
#: (0.5 = along it). "proposed": a learned proposal map (agent/proposals.py) picks each stroke's
#: cell, direction and length; the head's numbers refine them (0.5 = as proposed). "refined": as
#: proposed, with the fine map, whose local round refines each pick before the head does.
DIRECTIONS = ("absolute", "centred", "structure", "proposed", "refined")
#: The modes whose strokes come from a proposal map.
PROPOSING = ("proposed", "refined")
#: How far (in cells) a proposed stroke's middle can move from its cell's centre.
PROPOSED_REACH_CELLS = 1.5


def select_cells(error: torch.Tensor, k: int, grid: int = GRID, suppress: int = SUPPRESS,
                 generator: torch.Generator | None = None,
                 sharpness: float | torch.Tensor = 2.0) -> torch.Tensor:
    """``k`` distinct cells of an error map ``(B, 1, H, W)`` → ``(B, k)`` flat cell indices.

    Cells are drawn with probability ∝ error^sharpness (Gumbel top-k, so distinct), after
    suppressing the neighbours of each pick; always taking the very worst cells made the agent
    repaint one spot it could not fix. Not differentiable (the learned offsets are).
    ``sharpness`` may differ per map: a tensor ``(B, 1, 1)``.
    """
    f = error.shape[-1] // grid
    e = (F.avg_pool2d(error, f) if f * grid == error.shape[-1] else F.adaptive_avg_pool2d(error, grid))[:, 0]
    b = e.shape[0]
    logp = sharpness * torch.log(e.clamp_min(1e-6))
    u = torch.rand(logp.shape, generator=generator, device=e.device).clamp(1e-9, 1 - 1e-9)
    score = logp - torch.log(-torch.log(u))  # Gumbel perturbation
    return spread_top_k(score.reshape(b, -1), k, grid, suppress)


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


def isophote_turns(target: torch.Tensor) -> torch.Tensor:
    """The isophote direction of each pixel of ``target`` ``(B, 3, s, s)`` as a fraction of a full
    turn, flat ``(B, s²)``: what a structure actor turns its strokes away from. A painting's target
    does not change, so a rollout computes this once (:meth:`Actor.forward`'s ``turns``)."""
    return isophote_angles(target, smooth=3).flatten(1) / (2 * math.pi)


def _turn_at(turns: torch.Tensor, points: torch.Tensor, size: int) -> torch.Tensor:
    """``turns`` ``(B, s²)`` at ``points`` ``(B, k, 2)`` (canvas units) → ``(B, k, 1)``; the nearest
    pixel's, so not differentiable in the points (the network's turn away from it is)."""
    ij = (points * size).long().clamp(0, size - 1)
    return turns.gather(1, ij[..., 1] * size + ij[..., 0])[..., None]


class Actor(nn.Module):
    """Observation (canvas, target, step, coords[, mask]: 9–10 × 64²) → ``strokes × 6`` in [0, 1].

    Where to paint is the hard part to learn from scratch on a CPU budget (a plain CNN regressor
    first learns one fixed set of strokes for every canvas). So the actor is structured: each
    stroke of the bundle starts in one of the grid cells with the largest remaining error
    (weighted by the content mask when the policy has one), and the network learns, from the
    features at that cell and of the whole picture, the exact start (an offset of up to
    ±``REACH_CELLS`` cells), direction, length and bend. The output is the same 6-number action as
    a plain actor's, so environment, critic and replay are unchanged.

    With ``direction="structure"`` the learned point is the stroke's middle and the network's
    direction number turns the stroke away from the target's isophote there (the way a painter
    follows a form) instead of naming a direction outright: the absolute-direction policies (bundled
    until session 4) had collapsed onto near-vertical strokes (94 % of directions within ±36° of
    straight up on 16 val faces), which the exact search never paints. The action handed on is the
    plain one either way (start, absolute direction, ...), so decoding, environment and critic do
    not change.
    With ``direction="proposed"`` the cells are not drawn at random from the error map: a learned
    proposal map (:class:`~brushbot.agent.proposals.ProposalMap`, trained on exact gains) rates a
    few straight strokes centred on every cell, the bundle takes the best-rated ones, and the
    head, told which stroke was proposed, moves its middle (±``PROPOSED_REACH_CELLS``), turns,
    lengthens and bends it (all 0.5 = as proposed). With ``direction="refined"`` the map is the
    fine one, whose local rounds move, turn and resize each pick before the head refines it (the
    head starts at exactly "as proposed").
    ``max_length`` (canvas units) is the brush's, to find the start of a centred stroke;
    ``map_features`` the learned features of a proposal map (0: its closed-form prior alone).
    """

    def __init__(self, strokes: int = 5, width: int = 16, obs_size: int = 64, in_ch: int = 9,
                 direction: str = "absolute", max_length: float = 0.5, map_features: int = 8) -> None:
        super().__init__()
        if direction not in DIRECTIONS:
            raise ValueError(f"unknown direction mode {direction!r}; choose from {', '.join(DIRECTIONS)}")
        self.strokes, self.obs_size, self.in_ch, self.direction = strokes, obs_size, in_ch, direction
        self.max_length = max_length
        self.sharpness = 2.0  # how strongly the cell choice prefers the worst cells
        #: a refined head trained only on a painting's first this many strokes (``brushbot train
        #: --as-painted``) refines only those; after them the closed-form and exact rounds' choice
        #: is painted as it is (None: the head refines every stroke)
        self.head_strokes: int | None = None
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
        # a proposal's bin, one-hot; refined: also its local round's shift (cells), turn (bins) and length
        extra = {"proposed": HEAD_BINS, "refined": HEAD_BINS + 4}.get(direction, 0)
        self.head = nn.Sequential(nn.Linear(width * 2 * 9 + 128 + strokes + extra, 192),
                                  nn.LeakyReLU(0.2, inplace=True), nn.Linear(192, 6))
        if direction in PROPOSING:
            self.propose = ProposalMap(in_ch, GRID, max_length, features=map_features, fine=direction == "refined")
        if direction == "refined":  # start as proposed: a random head only spoils the refined strokes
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

    def _neutral_now(self, painting: CanvasFeatures | None = None) -> bool:
        """Whether the head is skipped, painting (no gradients): a proposing actor's neutral head
        outputs 0.5 whatever it sees, and a head trained only on the first strokes is not used
        past its :attr:`head_strokes` in ``painting``."""
        if self.direction not in PROPOSING or torch.is_grad_enabled():
            return False
        past_head = self.head_strokes is not None and painting is not None and painting.done >= self.head_strokes
        return past_head or not self.head_acts()

    def reads_observation(self, painting: CanvasFeatures | None) -> bool:
        """Whether :meth:`forward` reads the observation's pixels: not a fine map with no learned
        features, given a painting's full-resolution features, and a neutral head at paint time
        (then a rollout need not refresh the observation: the same strokes, less work)."""
        return not (self.direction == "refined" and painting is not None and not self.propose.features
                    and self._neutral_now(painting))

    def chosen_strokes(self, painting: CanvasFeatures | None) -> ChosenStrokes | None:
        """The strokes of the last bundle when they are the exact round's choice unchanged (a
        neutral head at paint time), with the coverage it measured them by; else None (then the
        actor's action is decoded and composited)."""
        if painting is None or painting.chosen is None or not self._neutral_now(painting):
            return None
        return painting.chosen

    def error_map(self, obs: torch.Tensor) -> torch.Tensor:
        err = (obs[:, 0:3] - obs[:, 3:6]).abs().mean(1, keepdim=True)
        if self.in_ch > 9:
            err = err * (0.05 + obs[:, 9:10])  # content mask channel
        return err

    def proposals(self, obs: torch.Tensor) -> torch.Tensor:
        """The proposal map ``(B, BINS, g, g)``: predicted gain of each cell's straight strokes (in
        the units of ``learning/proposal_loss.py``). Only for ``direction="proposed"``."""
        return self.propose(obs)

    def forward(self, obs: torch.Tensor, with_logits: bool = False,
                generator: torch.Generator | None = None, sharpness: float | torch.Tensor | None = None,
                turns: torch.Tensor | None = None, explore: float | torch.Tensor = 0.0, strokes: int | None = None,
                painting: CanvasFeatures | None = None):
        """Actions ``(B, k, 6)``; with ``with_logits`` also the head's pre-sigmoid outputs, which the
        trainer keeps small so the sigmoids do not saturate (a saturated actor stops learning).
        ``sharpness`` overrides the trained cell-choice sharpness (a paint-time setting);
        ``turns`` is :func:`isophote_turns` of the observed target, if already known.
        A proposed actor chooses its cells greedily from its proposal map, ``explore`` is the scale
        of the Gumbel noise it adds to them in training; it has no use for ``sharpness``.
        ``strokes`` paints a bundle of another size than the trained one (a paint-time setting:
        :func:`~brushbot.agent.rollout.bundle_sizes`); the head is told each stroke's rank as the
        trained slot of the same rank fraction. ``painting``: a fine map's features of the
        full-resolution canvases (:class:`~brushbot.agent.proposals.CanvasFeatures`, updated)."""
        b = obs.shape[0]
        k = self.strokes if strokes is None else strokes
        g = obs.shape[-1] // 4
        if g != GRID:
            raise ValueError(f"observation size {self.obs_size} gives a {g}² feature grid, expected {GRID}²")
        extra: list[torch.Tensor] = []
        centre = None
        neutral = self._neutral_now(painting)  # then painting skips computing what the head would see
        if self.direction in PROPOSING:
            phi = self.propose.pixel_features(obs, painting)
            gains = self.propose.rate(phi, painting).detach()
            cells, bins = select_proposals(gains, k, explore=explore, generator=generator, max_length=self.max_length)
            base_turn, base_length = bin_turn_length(bins)
            if not neutral:
                extra = [F.one_hot(head_bins(bins), HEAD_BINS).to(obs.dtype)]
            if self.direction == "refined":
                centre, fine_turn, base_length = self.propose.refine(phi, cells, bins, painting)
                chosen = self.chosen_strokes(painting)
                if chosen is not None:  # what the rest would compute from them, to float rounding
                    action = chosen.action(self.max_length)
                    return (action, obs.new_zeros(b, k, 6)) if with_logits else action
                if not neutral:
                    shift = (centre - cell_centres(g, str(obs.device))[cells]) * g
                    twist = torch.remainder(fine_turn - base_turn + 0.5, 1.0) - 0.5  # a turn fraction
                    extra.append(torch.cat([shift, twist * (2 * ANGLES), base_length], -1))
                base_turn = fine_turn
        else:
            s = self.sharpness if sharpness is None else sharpness
            cells = select_cells(self.error_map(obs), k, generator=generator, sharpness=s)
        h1, _, h2 = self.head
        if neutral:
            logits = obs.new_zeros(b, k, 6)
        else:
            feat, ctx = self._features(obs.contiguous(memory_format=torch.channels_last))  # channels-last: faster
            local = neighbourhoods(feat, cells)  # (B, k, 2w·9)
            slot = _slots(self.strokes, k, str(obs.device)).expand(b, k, self.strokes)
            hidden = F.leaky_relu_(F.linear(torch.cat([local, ctx[:, None].expand(b, k, -1), slot, *extra], -1),
                                            h1.weight, h1.bias), 0.2)
            logits = F.linear(hidden, h2.weight, h2.bias)
        raw = torch.sigmoid(logits)
        if centre is None:
            centre = cell_centres(g, str(obs.device))[cells]  # (B, k, 2)
        reach = PROPOSED_REACH_CELLS if self.direction in PROPOSING else REACH_CELLS
        point = (centre + (raw[..., :2] - 0.5) * (2 * reach / g)).clamp(0.0, 1.0)
        turn = raw[..., 2:3]
        length = raw[..., 3:4]
        if self.direction in PROPOSING:
            turn = torch.remainder(turn - 0.5 + base_turn, 1.0)
            length = (base_length + length - 0.5).clamp(0.0, 1.0)
        if self.direction == "structure":
            turns = isophote_turns(obs[:, 3:6]) if turns is None else turns
            turn = torch.remainder(turn - 0.5 + _turn_at(turns, point.detach(), obs.shape[-1]), 1.0)
        if self.direction == "absolute":
            start = point
        else:  # the point is the middle of the chord: step back half the stroke's length
            theta = turn * (2 * math.pi)
            half = length * (self.max_length / 2)
            unit = torch.cat([theta.cos(), theta.sin()], -1)
            if self.direction in PROPOSING:  # paint the part on the paper, as the map rated it
                start, chord = chord_on_paper(point, unit, half)
                length = chord / self.max_length
            else:
                start = (point - half * unit).clamp(0.0, 1.0)
        action = torch.cat([start, turn, length, raw[..., 4:]], -1)
        return (action, logits) if with_logits else action
