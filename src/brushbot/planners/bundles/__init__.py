"""Painting a batch bundle by bundle with a painter of the agent layer (a trained actor or the
greedy painter): the part the greedy and policy planners share."""

from __future__ import annotations

import torch
import torch.nn.functional as F

from brushbot.agent.actor import Actor
from brushbot.agent.observation import EnvSpec
from brushbot.objectives.losses import pixel_losses, uses_mask
from brushbot.planners.base import Plan, Progress
from brushbot.planners.bundle_settings import BundleSettings
from brushbot.planners.bundles.rollout import paint_settings, rollout
from brushbot.planners.greedy.painter import GreedyPainter
from brushbot.render.raster import blank


def selection_loss(reward: str, masks: torch.Tensor | None) -> str:
    """The loss the best of several ways of painting a bundle is kept by: the reward's own, or
    plain L2 where it cannot be computed (gan: its discriminator is not shipped; a cm- loss with
    no mask)."""
    if reward in pixel_losses() and (masks is not None or not uses_mask(reward)):
        return reward
    return "l2"


def plan_bundles(painter: Actor | GreedyPainter, spec: EnvSpec, reward: str, settings: BundleSettings,
                 targets: torch.Tensor, strokes: int, *, masks: torch.Tensor | None = None,
                 canvas: torch.Tensor | None = None, progress: Progress | None = None,
                 palette: torch.Tensor | None = None) -> Plan:
    """Paint a batch (e.g. all tiles at once). Non-square targets are padded square with white
    paper; strokes that land only on the padding are dropped. ``palette`` ``(K, 3)``: strokes the
    exact round picks are painted, in the loop, with the paint nearest their fitted colour."""
    if spec.use_mask and masks is None:
        from brushbot.perception.content_mask import content_masks

        masks = content_masks(targets)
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
    schedule = paint_settings(strokes, spec, painter.placement, settings.late_bundle, settings.middle_bundle,
                              settings.exact, over_painted=canvas is not None)
    done = torch.tensor(schedule["sizes"]).cumsum(0).tolist()

    def on_step(i: int, _canvas: torch.Tensor) -> None:
        if progress:
            progress(done[i - 1], strokes)

    with torch.inference_mode():
        ctrl, rgb, final = rollout(painter, targets, spec, reward=reward, canvas=start, on_step=on_step, masks=masks,
                                   seed=settings.seed, samples=settings.samples,
                                   select_loss=selection_loss(reward, masks), palette=palette,
                                   mask_floor=settings.mask_floor, **schedule)
    ctrl, rgb = ctrl[:, :strokes], rgb[:, :strokes]
    scale = side / w  # painter canvas units → this canvas's units (width = 1)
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
