"""Running a trained actor: paint a batch of targets stroke bundle by stroke bundle."""

from __future__ import annotations

import torch

from brushbot.learning.actions import decode
from brushbot.learning.env import EnvSpec, observe, static_obs
from brushbot.learning.networks import Actor
from brushbot.render.fitted import composite_fitted
from brushbot.render.raster import blank


@torch.no_grad()
def rollout(actor: Actor, targets: torch.Tensor, spec: EnvSpec, steps: int | None = None,
            canvas: torch.Tensor | None = None, on_step=None, seed: int = 0,
            masks: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Paint ``targets`` ``(B, 3, H, W)`` (square) for ``steps`` bundles.

    Returns control points ``(B, steps·k, 3, 2)`` in canvas units, their colours ``(B, steps·k, 3)``
    and the final canvases. The step counter fed to the actor saturates at the trained horizon,
    so longer paintings keep going in the policy's "finishing" mode. ``seed`` fixes the actor's
    random choice among high-error cells, so a painting is reproducible.
    """
    gen = torch.Generator(device=targets.device).manual_seed(seed)
    was_training = actor.training
    actor.eval()
    b, _, h, w = targets.shape
    steps = spec.max_steps if steps is None else steps
    canvas = blank(b, h, w, device=targets.device) if canvas is None else canvas
    ctrls, cols = [], []
    static = static_obs(targets, spec, masks)
    for t in range(steps):
        step = torch.full((b,), min(t, spec.max_steps - 1), device=targets.device)
        action = actor(observe(canvas, targets, step, spec, static=static), generator=gen)
        ctrl = decode(action, spec.brush)
        canvas, rgb = composite_fitted(canvas, ctrl, targets, spec.brush)
        ctrls.append(ctrl)
        cols.append(rgb)
        if on_step is not None:
            on_step(t + 1, canvas)
    actor.train(was_training)
    return torch.cat(ctrls, 1), torch.cat(cols, 1), canvas
