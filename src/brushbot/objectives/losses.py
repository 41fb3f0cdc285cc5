"""The rewards a painting is planned and trained for, each defined once in :data:`REWARDS`.

A reward is r = L(c_t, y) − L(c_{t+1}, y) for a loss L that maps canvases and targets
``(B, 3, H, W)`` (and an optional mask ``(B, 1, H, W)`` in [0, 1]) to one number per sample
``(B,)``, so rewards are per sample (the CML code broadcast a ``(B,)`` loss against ``(B, 1)`` and
mixed samples up).

- ``l2``: (c − y)²
- ``l1``: L1* = min(|c − y|, λ), λ = 0.2 — clipping stops one big error from dominating
- ``cm-l2`` / ``cm-l1``: the same, times the normalised content mask of the target
- ``gan``: 1 − D(c, y) with a WGAN-GP discriminator (see :mod:`brushbot.objectives.discriminator`)

Everything that depends on the reward reads its :class:`Reward`: the per-pixel error planners
score strokes by, whether best colours and exact gains have L2's closed form, the exact round's
gain where they do not, the training loss and its scale. Adding a reward is one entry here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import torch

from brushbot.objectives.discriminator import Discriminator, gan_loss
from brushbot.objectives.gains import PixelError, clipped_l1_gains, painted_gains

#: L1* clipping threshold used by the CML code.
L1_CLIP = 0.2

#: The least weight a content-masked loss gives a pixel when painting: the paper's min–max mask is 0
#: on flat backgrounds, and a planner scoring by mask × error never paints there (measured on
#: faces/train, greedy cm-l1, 200 strokes: 13 % of paintings 5–25× the plain-loss MSE, the
#: background left white). Training rewards keep the paper's loss.
MASK_FLOOR = 0.25


def squared_error(canvas: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    diff = canvas - target
    return diff * diff


def clipped_abs_error(canvas: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    return (canvas - target).abs().clamp(max=L1_CLIP)


@dataclass(frozen=True)
class Reward:
    """One reward: what planners score strokes by when painting for it, and what training rewards."""

    name: str
    error: PixelError | None
    """Per-pixel error, the shape of its inputs; None for a learned loss (``critic``), which no
    planner can score strokes by."""
    masked: bool = False
    """The error is weighted by the target's content mask (at paint time :func:`paint_weight`)."""
    scored_by: str | None = None
    """The reward whose per-pixel error planners rank strokes by when painting for this one (None:
    its own). Each pixel reward by its own loss (the greedy planner's exact round: L2 from a few sums
    per stroke, other errors pixel by pixel), so cm-l1 optimises what its name says; the
    closed-form proposals it ranks are screened by (weighted) L2. gan: plain L2."""
    fast_gains: Callable[..., torch.Tensor] | None = None
    """A faster :func:`~brushbot.objectives.gains.painted_gains` for this error (same arguments
    after ``error``); None paints every stroke."""
    critic: Callable[[Discriminator, torch.Tensor, torch.Tensor], torch.Tensor] | None = None
    """The loss from a discriminator trained alongside the painter (gan), instead of ``error``."""
    training_scale: float = 100.0
    """What training multiplies the reward by (pixel losses' differences are small)."""

    @property
    def closed_form(self) -> bool:
        """Squared error: best colours by least squares and exact gains from a few sums per stroke."""
        return self.error is squared_error

    def stroke_gains(self, o: torch.Tensor, y: torch.Tensor, wt: torch.Tensor, alpha: torch.Tensor,
                     colour: torch.Tensor) -> torch.Tensor:
        """Exact gains ``(k, m)`` of strokes on their pixels (:mod:`brushbot.objectives.gains`)."""
        if self.fast_gains is not None:
            return self.fast_gains(o, y, wt, alpha, colour)
        assert self.error is not None, f"reward {self.name!r} has no per-pixel error"
        return painted_gains(self.error, o, y, wt, alpha, colour)


_CLIPPED_L1_GAINS = partial(clipped_l1_gains, L1_CLIP)

REWARDS: dict[str, Reward] = {r.name: r for r in (
    Reward("l2", squared_error),
    Reward("l1", clipped_abs_error, fast_gains=_CLIPPED_L1_GAINS),
    Reward("cm-l2", squared_error, masked=True),
    Reward("cm-l1", clipped_abs_error, masked=True, fast_gains=_CLIPPED_L1_GAINS),
    Reward("gan", None, scored_by="l2", critic=gan_loss, training_scale=1.0),
)}


def reward(name: str) -> Reward:
    if name not in REWARDS:
        raise ValueError(f"unknown reward {name!r}; choose from {', '.join(REWARDS)}")
    return REWARDS[name]


def reward_names() -> tuple[str, ...]:
    return tuple(REWARDS)


def pixel_losses() -> tuple[str, ...]:
    """The rewards planners can score strokes by: those with a per-pixel error."""
    return tuple(name for name, r in REWARDS.items() if r.error is not None)


def pixel_error(name: str, canvas: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Per-pixel error map of a pixel loss (unweighted), same shape as the inputs."""
    error = REWARDS[name].error if name in REWARDS else None
    if error is None:
        raise ValueError(f"unknown pixel loss {name!r}; choose from {', '.join(pixel_losses())}")
    return error(canvas, target)


def uses_mask(name: str) -> bool:
    return reward(name).masked


def scoring_loss(name: str) -> str:
    """The per-pixel loss planners rank strokes by when painting for reward ``name``."""
    r = reward(name)
    return r.scored_by or r.name


def paint_weight(mask: torch.Tensor, floor: float = MASK_FLOOR) -> torch.Tensor:
    """Per-pixel weight of a content-masked loss at paint time: the mask raised to at least
    ``floor`` (:data:`MASK_FLOOR`), so the mask orders the work (subject first) without cutting
    the canvas."""
    return floor + (1.0 - floor) * mask


def weighted_mean(err: torch.Tensor, weight: torch.Tensor | None) -> torch.Tensor:
    """Mean over channels and pixels of ``err · weight`` per sample.

    The mask is *not* renormalised to mean 1: the paper multiplies by the min–max normalised
    mask, so a masked loss is smaller in scale; rewards are differences, so only scale changes.
    """
    if weight is not None:
        err = err * weight
    return err.flatten(1).mean(dim=1)


def image_loss(
    name: str, canvas: torch.Tensor, target: torch.Tensor, mask: torch.Tensor | None = None,
) -> torch.Tensor:
    """Loss per sample ``(B,)`` for one of :func:`pixel_losses`."""
    if uses_mask(name) and mask is None:
        raise ValueError(f"loss {name!r} needs a content mask")
    return weighted_mean(pixel_error(name, canvas, target), mask if uses_mask(name) else None)


def mse(canvas: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Plain MSE per sample: the yardstick every planner is compared with."""
    return (canvas - target).pow(2).flatten(1).mean(dim=1)


class Objective:
    """A reward bound to what its loss needs beyond the images: a critic's discriminator."""

    def __init__(self, name: str, disc: Discriminator | None = None) -> None:
        self.spec = reward(name)
        self.name = name
        self.disc = disc
        if self.spec.critic is not None and disc is None:
            raise ValueError(f"the {name} objective needs a discriminator")

    def loss(self, canvas: torch.Tensor, target: torch.Tensor, mask: torch.Tensor | None) -> torch.Tensor:
        if self.spec.critic is not None:
            assert self.disc is not None
            return self.spec.critic(self.disc, canvas, target)
        return image_loss(self.name, canvas, target, mask)

    def reward(self, c0: torch.Tensor, c1: torch.Tensor, target: torch.Tensor,
               mask: torch.Tensor | None) -> torch.Tensor:
        """r = L(c_t, y) − L(c_{t+1}, y) per sample."""
        return self.loss(c0, target, mask) - self.loss(c1, target, mask)
