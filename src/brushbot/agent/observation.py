"""What the actor sees: the environment's spec and the observation built from a canvas.

State = (canvas, target, step); the actor observes it at ``obs_size``² with CoordConv channels and,
for cm policies, the content mask. Shared by the greedy and policy planners (painting) and the
trainer.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from brushbot.agent.actor import coord_channels
from brushbot.core.brush import Brush
from brushbot.render.resample import downsample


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


def mask_channel(mask: torch.Tensor | None, spec: EnvSpec, like: torch.Tensor) -> list[torch.Tensor]:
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
    rest = torch.cat([coord_channels(b, s, target.device), *mask_channel(mask, spec, target)], dim=1)
    return StaticObs(downsample(target, s), rest)
