"""Running a trained actor: paint a batch of targets stroke bundle by stroke bundle."""

from __future__ import annotations

import torch

from brushbot.learning.actions import decode
from brushbot.learning.env import EnvSpec, observe, refresh, static_obs
from brushbot.learning.networks import Actor
from brushbot.objectives.losses import image_loss
from brushbot.render.fitted import composite_fitted
from brushbot.render.raster import blank


@torch.no_grad()
def rollout(actor: Actor, targets: torch.Tensor, spec: EnvSpec, steps: int | None = None,
            canvas: torch.Tensor | None = None, on_step=None, seed: int = 0,
            masks: torch.Tensor | None = None, samples: int = 1,
            select_loss: str = "l2") -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Paint ``targets`` ``(B, 3, H, W)`` (square) for ``steps`` bundles.

    Returns control points ``(B, steps·k, 3, 2)`` in canvas units, their colours ``(B, steps·k, 3)``
    and the final canvases. The step counter fed to the actor saturates at the trained horizon,
    so longer paintings keep going in the policy's "finishing" mode. ``seed`` fixes the actor's
    random choice among high-error cells, so a painting is reproducible.

    With ``samples`` > 1 every bundle is painted that many ways (the actor's cell choice is
    random) and the one that lowers ``select_loss`` most is kept: slower, better paintings.
    """
    gen = torch.Generator(device=targets.device).manual_seed(seed)
    was_training = actor.training
    actor.eval()
    b, _, h, w = targets.shape
    steps = spec.max_steps if steps is None else steps
    canvas = blank(b, h, w, device=targets.device) if canvas is None else canvas
    ctrls, cols = [], []
    many = samples > 1
    ys = targets.repeat_interleave(samples, 0) if many else targets
    ms = None if masks is None else (masks.repeat_interleave(samples, 0) if many else masks)
    static = static_obs(ys, spec, ms)
    pick = torch.arange(b, device=targets.device)
    obs = None
    for t in range(steps):
        step = min(t, spec.max_steps - 1)
        now = canvas.repeat_interleave(samples, 0) if many else canvas
        if obs is None:  # built once, in the actor's memory layout, then refreshed in place
            step0 = torch.full((len(ys),), step, device=targets.device)
            obs = observe(now, ys, step0, spec, static=static).contiguous(memory_format=torch.channels_last)
        else:
            refresh(obs, now, step, spec)
        action = actor(obs, generator=gen)
        ctrl = decode(action, spec.brush)
        canvas, rgb = composite_fitted(now, ctrl, ys, spec.brush)
        if many:
            best = image_loss(select_loss, canvas, ys, ms).view(b, samples).argmin(1)
            keep = pick * samples + best
            canvas, ctrl, rgb = canvas[keep], ctrl[keep], rgb[keep]
        ctrls.append(ctrl)
        cols.append(rgb)
        if on_step is not None:
            on_step(t + 1, canvas)
    actor.train(was_training)
    return torch.cat(ctrls, 1), torch.cat(cols, 1), canvas
