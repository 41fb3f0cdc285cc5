"""The paper's pixel losses, optionally weighted by a content mask.

Every loss maps canvases and targets ``(B, 3, H, W)`` (and an optional mask ``(B, 1, H, W)`` in
[0, 1]) to one number per sample ``(B,)``, so rewards are per sample (the CML code broadcast a
``(B,)`` loss against ``(B, 1)`` and mixed samples up).

- ``l2``: (c − y)²
- ``l1``: L1* = min(|c − y|, λ), λ = 0.2 — clipping stops one big error from dominating
- ``cm-l2`` / ``cm-l1``: the same, times the normalised content mask of the target
- ``gan``: 1 − D(c, y) with a WGAN-GP discriminator (see :mod:`brushbot.objectives.discriminator`)
"""

from __future__ import annotations

import torch

#: L1* clipping threshold used by the CML code.
L1_CLIP = 0.2

PIXEL_LOSSES = ("l2", "l1", "cm-l2", "cm-l1")
ALL_LOSSES = PIXEL_LOSSES + ("gan",)


def pixel_error(name: str, canvas: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Per-pixel error map of the base loss (``l2`` or ``l1``), same shape as the inputs."""
    base = name.removeprefix("cm-")
    diff = canvas - target
    if base == "l2":
        return diff * diff
    if base == "l1":
        return diff.abs().clamp(max=L1_CLIP)
    raise ValueError(f"unknown pixel loss {name!r}; choose from {', '.join(PIXEL_LOSSES)}")


def uses_mask(name: str) -> bool:
    return name.startswith("cm-")


#: The per-pixel loss the greedy planner's exact round ranks candidate strokes by, per reward
#: (``planners/greedy/exact.py``; a cm- loss weights it by the content mask): each pixel reward by its own
#: loss (L2 from a few sums per stroke, the clipped L1 pixel by pixel), so cm-l1 optimises what its
#: name says; the closed-form proposals it ranks are screened by (weighted) L2. gan has no pixel
#: loss: plain L2.
SCORING_LOSS = {"l2": "l2", "l1": "l1", "cm-l2": "cm-l2", "cm-l1": "cm-l1", "gan": "l2"}


#: The least weight a content-masked loss gives a pixel when painting: the paper's min–max mask is 0
#: on flat backgrounds, and a planner scoring by mask × error never paints there (measured on
#: faces/train, greedy cm-l1, 200 strokes: 13 % of paintings 5–25× the plain-loss MSE, the
#: background left white). Training rewards keep the paper's loss.
MASK_FLOOR = 0.25


def paint_weight(mask: torch.Tensor, floor: float = MASK_FLOOR) -> torch.Tensor:
    """Per-pixel weight of a content-masked loss at paint time: the mask raised to at least
    ``floor`` (:data:`MASK_FLOOR`), so the mask orders the work (subject first) without cutting
    the canvas."""
    return floor + (1.0 - floor) * mask


def scoring_loss(reward: str) -> str:
    """The per-pixel loss :data:`SCORING_LOSS` gives ``reward``."""
    if reward not in SCORING_LOSS:
        raise ValueError(f"unknown reward {reward!r}; choose from {', '.join(SCORING_LOSS)}")
    return SCORING_LOSS[reward]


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
    """Loss per sample ``(B,)`` for one of :data:`PIXEL_LOSSES`."""
    if uses_mask(name) and mask is None:
        raise ValueError(f"loss {name!r} needs a content mask")
    return weighted_mean(pixel_error(name, canvas, target), mask if uses_mask(name) else None)


def mse(canvas: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Plain MSE per sample: the yardstick every planner is compared with."""
    return (canvas - target).pow(2).flatten(1).mean(dim=1)


def reward(loss_before: torch.Tensor, loss_after: torch.Tensor) -> torch.Tensor:
    """r = L(c_t, y) − L(c_{t+1}, y), per sample."""
    return loss_before - loss_after
