"""Local search around the actor's own strokes, as a training target (policy improvement).

The reward gradient through an opaque stroke's soft edge only says how to nudge it; it cannot
say "turn it 40°" or "make it twice as long". So, for each stroke the actor proposes, a few
perturbed copies are scored exactly (each painted alone on the current canvas, best colour in
closed form, the same scorer the search planner uses) and the best of them — the actor's own
stroke included, so the target is never worse — becomes a regression target for the actor.
This is the search planner's strength distilled into the policy, at ~16 scored strokes per
proposal instead of the ~400 the search spends per stroke.
"""

from __future__ import annotations

import torch

from brushbot.agent.actions import decode
from brushbot.core.brush import Brush
from brushbot.planners.scoring import stroke_gains

#: Perturbation scale per action number: start x, y (canvas units), direction (turns), length,
#: bend, shift (fractions).
NOISE = (0.03, 0.03, 0.06, 0.15, 0.15, 0.15)


@torch.no_grad()
def improved_actions(actions: torch.Tensor, canvas: torch.Tensor, target: torch.Tensor,
                     weight: torch.Tensor | None, loss: str, brush: Brush, samples: int,
                     generator: torch.Generator) -> tuple[torch.Tensor, torch.Tensor]:
    """Best of each stroke and ``samples`` perturbations of it: ``(B, k, 6)`` → ``(B, k, 6)``,
    with the gain of the best over the actor's own stroke ``(B, k)`` (≥ 0)."""
    b, k, p = actions.shape
    sigma = torch.tensor(NOISE, dtype=actions.dtype, device=actions.device)
    noise = torch.randn((b, k, samples, p), generator=generator, device=actions.device) * sigma
    cand = torch.cat([actions[:, :, None], actions[:, :, None] + noise], 2)  # own stroke first
    cand[..., 2] = cand[..., 2].remainder(1.0)  # direction wraps around the turn
    cand = cand.clamp(0.0, 1.0)
    ctrl = decode(cand, brush).reshape(b, k * (samples + 1), 3, 2)
    gain, _ = stroke_gains(ctrl, canvas, target, weight, loss, brush)
    gain = gain.view(b, k, samples + 1)
    best = gain.argmax(-1)  # (B, k)
    chosen = cand.gather(2, best[..., None, None].expand(b, k, 1, p)).squeeze(2)
    return chosen, gain.gather(2, best[..., None]).squeeze(-1) - gain[..., 0]
