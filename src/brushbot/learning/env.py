"""The painting environment, as pure functions over batches (the agent is model-based).

State = (canvas, target, step). An action is a bundle of strokes; the transition paints them with
their best opaque colours on the differentiable renderer, so the actor's gradient can flow
through the very transition the environment uses.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F

from brushbot.core.brush import Brush
from brushbot.learning.actions import decode
from brushbot.learning.networks import coord_channels
from brushbot.objectives.discriminator import Discriminator, gan_loss
from brushbot.objectives.losses import image_loss
from brushbot.render.fitted import composite_fitted


@dataclass(frozen=True)
class EnvSpec:
    """What the agent paints with and for how long."""

    brush: Brush = Brush()
    strokes_per_step: int = 5
    max_steps: int = 40
    obs_size: int = 64
    use_mask: bool = False
    """Feed the content mask to actor and critic (an option of the CML code; our cm policies)."""

    @property
    def actor_channels(self) -> int:
        return 9 + int(self.use_mask)

    @property
    def critic_channels(self) -> int:
        return 12 + int(self.use_mask)


def downsample(x: torch.Tensor, size: int) -> torch.Tensor:
    if x.shape[-1] == size:
        return x
    if x.shape[-1] % size == 0 and x.shape[-2] % size == 0:  # exact box filter, much faster
        return F.avg_pool2d(x, x.shape[-1] // size)
    return F.adaptive_avg_pool2d(x, size)


def _mask_channel(mask: torch.Tensor | None, spec: EnvSpec, like: torch.Tensor) -> list[torch.Tensor]:
    if not spec.use_mask:
        return []
    if mask is None:
        raise ValueError("this policy observes the content mask: pass masks")
    return [downsample(mask, spec.obs_size).to(like.dtype)]


def observe(canvas: torch.Tensor, target: torch.Tensor, step: torch.Tensor, spec: EnvSpec,
            mask: torch.Tensor | None = None, static: StaticObs | None = None) -> torch.Tensor:
    """Actor input ``(B, 9[+1], obs, obs)``: canvas, target, step/T, CoordConv[, mask].

    ``static`` (from :func:`static_obs`) reuses the parts that do not change during a painting.
    """
    b = canvas.shape[0]
    s = spec.obs_size
    t = (step.float() / spec.max_steps).view(b, 1, 1, 1).expand(b, 1, s, s)
    if static is None:
        static = static_obs(target, spec, mask)
    return torch.cat([downsample(canvas, s), static.target, t, static.rest], dim=1)


def refresh(obs: torch.Tensor, canvas: torch.Tensor, step: int, spec: EnvSpec) -> torch.Tensor:
    """Update an observation from :func:`observe` in place for the next step of a painting: only
    the canvas and step channels change (no new tensor per step when painting, where a step's
    time goes to the number of operations)."""
    obs[:, 0:3] = downsample(canvas, spec.obs_size)
    obs[:, 6].fill_(torch.tensor(float(step)) / spec.max_steps)  # float32 division, as observe does
    return obs


@dataclass
class StaticObs:
    target: torch.Tensor  # (B, 3, obs, obs)
    rest: torch.Tensor  # (B, 2[+1], obs, obs): CoordConv[, mask]


def static_obs(target: torch.Tensor, spec: EnvSpec, mask: torch.Tensor | None = None) -> StaticObs:
    b, s = target.shape[0], spec.obs_size
    rest = torch.cat([coord_channels(b, s, target.device), *_mask_channel(mask, spec, target)], dim=1)
    return StaticObs(downsample(target, s), rest)


def critic_input(canvas0: torch.Tensor, canvas1: torch.Tensor, target: torch.Tensor,
                 step: torch.Tensor, spec: EnvSpec, mask: torch.Tensor | None = None) -> torch.Tensor:
    b = canvas0.shape[0]
    s = spec.obs_size
    t = (step.float() / spec.max_steps).view(b, 1, 1, 1).expand(b, 1, s, s)
    return torch.cat([downsample(canvas0, s), downsample(canvas1, s), downsample(target, s), t,
                      coord_channels(b, s, canvas0.device), *_mask_channel(mask, spec, canvas0)], dim=1)


def transition(canvas: torch.Tensor, target: torch.Tensor, action: torch.Tensor,
               spec: EnvSpec) -> torch.Tensor:
    """Paint an action ``(B, k, 6)`` onto the canvases; differentiable in the action."""
    ctrl = decode(action, spec.brush)
    new, _ = composite_fitted(canvas, ctrl, target, spec.brush)
    return new


class Objective:
    """The loss L(c, y) a reward is built on; ``gan`` carries its discriminator."""

    def __init__(self, name: str, disc: Discriminator | None = None) -> None:
        self.name = name
        self.disc = disc
        if name == "gan" and disc is None:
            raise ValueError("the gan objective needs a discriminator")

    def loss(self, canvas: torch.Tensor, target: torch.Tensor, mask: torch.Tensor | None) -> torch.Tensor:
        if self.name == "gan":
            assert self.disc is not None
            return gan_loss(self.disc, canvas, target)
        return image_loss(self.name, canvas, target, mask)

    def reward(self, c0: torch.Tensor, c1: torch.Tensor, target: torch.Tensor,
               mask: torch.Tensor | None) -> torch.Tensor:
        """r = L(c_t, y) − L(c_{t+1}, y) per sample."""
        return self.loss(c0, target, mask) - self.loss(c1, target, mask)
