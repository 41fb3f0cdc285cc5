"""Policy planner: a trained painting agent chooses the strokes (fast: no search at paint time)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import torch
import torch.nn.functional as F

from brushbot.agent.policy_file import LoadedPolicy, load_policy
from brushbot.agent.rollout import LATE_BUNDLE, MIDDLE_BUNDLE, paint_settings, rollout
from brushbot.core.brush import Brush
from brushbot.core.errors import InputError
from brushbot.objectives.losses import PIXEL_LOSSES, uses_mask
from brushbot.planners.base import Plan, Progress
from brushbot.render.raster import blank

#: Names of the policies shipped in weights/policies/.
BUNDLED = ("cm-l1", "l1", "l2", "cm-l2", "gan")



def policy_path(name: str) -> Path:
    """A bundled policy by name, or a path to a policy file."""
    p = Path(name)
    if p.suffix == ".pt" or p.exists():
        if not p.is_file():
            raise InputError(f"no such policy file: {p}")
        return p
    if name not in BUNDLED:
        raise InputError(f"unknown policy {name!r}; bundled: {', '.join(BUNDLED)} (or give a .pt file)")
    from brushbot.perception.weights_path import weights_file

    return weights_file(f"policies/{name}.pt")


@dataclass
class PolicyPlanner:
    policy: LoadedPolicy
    policy_name: str
    samples: int = 1
    """Paint each bundle this many ways (the actor's cell choice is random) and keep the one that
    lowers the policy's own loss most: ``samples``× the work for a closer painting."""
    seed: int = 0
    late_bundle: int | None = LATE_BUNDLE
    """Strokes per bundle from half the trained horizon on (None: the trained bundle size)."""
    middle_bundle: int | None = MIDDLE_BUNDLE
    """Strokes per bundle before that, from 15 % of the horizon on (None: the trained size)."""
    exact: bool = True
    """Score the fine round's best variants exactly on the canvas from a quarter of the trained
    horizon on (``agent/exact.py``): closer paintings, a little slower."""
    name: str = field(default="policy")

    @classmethod
    def from_name(cls, name: str, samples: int = 1, seed: int = 0) -> PolicyPlanner:
        return cls(load_policy(policy_path(name)), name, samples=samples, seed=seed)

    def _selection_loss(self, masks: torch.Tensor | None) -> str:
        reward = self.reward
        if reward in PIXEL_LOSSES and (masks is not None or not uses_mask(reward)):
            return reward
        return "l2"  # gan: its discriminator is not shipped; plain L2 judges the samples

    @property
    def reward(self) -> str:
        return self.policy.reward

    def plan(self, targets: torch.Tensor, strokes: int, brush: Brush, *,
             masks: torch.Tensor | None = None, canvas: torch.Tensor | None = None,
             progress: Progress | None = None, palette: torch.Tensor | None = None) -> Plan:
        """Paint a batch (e.g. all tiles at once). Non-square targets are padded square with
        white paper; strokes that land only on the padding are dropped. ``palette`` is not used
        in the loop (the rollout fits each stroke's colour itself): the caller snaps the colours
        to it afterwards."""
        spec = self.policy.spec
        if spec.use_mask and masks is None:
            from brushbot.agent.observation import MASK_SHORT_SIDE
            from brushbot.perception.content_mask import content_masks

            masks = content_masks(targets, short_side=MASK_SHORT_SIDE)
        if not spec.use_mask:
            masks = None
        b, _, h, w = targets.shape
        side = max(h, w)
        start = blank(b, h, w) if canvas is None else canvas
        if h != w:
            pad = (0, side - w, 0, side - h)
            targets = F.pad(targets, pad, value=1.0)
            start = F.pad(start, pad, value=1.0)
            if masks is not None:
                masks = F.pad(masks, pad, value=0.0)
        settings = paint_settings(strokes, spec, self.policy.actor.direction, self.late_bundle, self.middle_bundle,
                                  self.exact)
        done = torch.tensor(settings["sizes"]).cumsum(0).tolist()

        def on_step(i: int, _canvas: torch.Tensor) -> None:
            if progress:
                progress(done[i - 1], strokes)

        with torch.inference_mode():
            ctrl, rgb, final = rollout(self.policy.actor, targets, spec, canvas=start, on_step=on_step, masks=masks,
                                       seed=self.seed, samples=self.samples, select_loss=self._selection_loss(masks),
                                       **settings)
        ctrl, rgb = ctrl[:, :strokes], rgb[:, :strokes]
        scale = side / w  # policy canvas units → this canvas's units (width = 1)
        ctrl = ctrl * scale
        if h != w:
            ctrl, rgb = _drop_outside(ctrl, rgb, h / w)
            final = final[..., :h, :w]
        return Plan(ctrl, rgb, final)


def _drop_outside(ctrl: torch.Tensor, rgb: torch.Tensor, aspect: float) -> tuple[torch.Tensor, torch.Tensor]:
    """Drop strokes with no control point on the canvas (they were painted on the white padding)
    and clip the rest to the canvas. Only one painting is ever padded (the whole pass; tiles are
    square), so a batch of one keeps its own stroke count."""
    hi = torch.tensor([1.0, aspect], dtype=ctrl.dtype)
    if ctrl.shape[0] == 1:
        keep = ((ctrl[0] >= 0) & (ctrl[0] <= hi)).all(-1).any(-1)
        ctrl, rgb = ctrl[:, keep], rgb[:, keep]
    return torch.minimum(torch.maximum(ctrl, torch.zeros(2, dtype=ctrl.dtype)), hi), rgb
