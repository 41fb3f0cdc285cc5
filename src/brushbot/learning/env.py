"""The painting environment for training, as pure functions over batches (the agent is model-based).

State = (canvas, target, step). An action is a bundle of strokes; the transition paints them with
their best opaque colours on the differentiable renderer, so the actor's gradient can flow
through the very transition the environment uses.
"""

from __future__ import annotations

import torch

from brushbot.agent.actor import coord_channels
from brushbot.agent.observation import EnvSpec, mask_channel
from brushbot.planners.actions import decode
from brushbot.render.fitted import composite_fitted
from brushbot.render.resample import downsample


def critic_input(canvas0: torch.Tensor, canvas1: torch.Tensor, target: torch.Tensor,
                 step: torch.Tensor, spec: EnvSpec, mask: torch.Tensor | None = None) -> torch.Tensor:
    b = canvas0.shape[0]
    s = spec.obs_size
    t = (step.float() / spec.max_steps).view(b, 1, 1, 1).expand(b, 1, s, s)
    return torch.cat([downsample(canvas0, s), downsample(canvas1, s), downsample(target, s), t,
                      coord_channels(b, s, canvas0.device), *mask_channel(mask, spec, canvas0)], dim=1)


def transition(canvas: torch.Tensor, target: torch.Tensor, action: torch.Tensor,
               spec: EnvSpec) -> torch.Tensor:
    """Paint an action ``(B, k, 6)`` onto the canvases; differentiable in the action."""
    ctrl = decode(action, spec.brush)
    new, _ = composite_fitted(canvas, ctrl, target, spec.brush)
    return new

