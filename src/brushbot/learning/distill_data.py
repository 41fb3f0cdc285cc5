"""What the ranker learns from: painting states, each labelled with every proposal's refined gain.

A state is the canvas before one bundle of a painting made as ``brushbot paint`` paints (its
bundle sizes, the exact round from the first stroke): first by the map's own picks (a neutral
ranker), then, DAgger-style, by the ranker being trained, so it learns on the canvases it makes
itself. Every cell × direction proposal of a state (``placement/shortlist.py::proposal_table``)
is labelled with the exact gain under the reward it would have once refined as painting refines a
pick — what the shortlist would find if it refined them all.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import torch

from brushbot.agent.observation import EnvSpec, observe
from brushbot.agent.placement.shortlist import MAP_UNTIL, ShortlistPlacement, proposal_table
from brushbot.objectives.losses import paint_weight, scoring_loss, uses_mask
from brushbot.planners.bundles.rollout import Painter, paint_settings, rollout

Progress = Callable[[int, int], None]


@dataclass
class Labelled:
    """Per state: the observation ``(N, C, s, s)`` (float16: the states of a run fit in memory),
    the closed-form map ``(N, BINS, g, g)``, every proposal as a flat map class ``(N, n)``
    (bin · g² + cell) and its refined exact gain ``(N, n)``; ``painting`` ``(N,)`` numbers the
    painting each came from (held-out data are whole paintings)."""

    obs: torch.Tensor
    gains: torch.Tensor
    classes: torch.Tensor
    refined: torch.Tensor
    painting: torch.Tensor

    def __len__(self) -> int:
        return len(self.classes)

    def join(self, other: Labelled) -> Labelled:
        return Labelled(*(torch.cat([getattr(self, f), getattr(other, f)]) for f in FIELDS))

    def subset(self, idx: torch.Tensor) -> Labelled:
        return Labelled(*(getattr(self, f)[idx] for f in FIELDS))

    def as_dict(self) -> dict[str, torch.Tensor]:
        return {f: getattr(self, f) for f in FIELDS}


FIELDS = ("obs", "gains", "classes", "refined", "painting")


def _weight(reward: str, masks: torch.Tensor | None) -> torch.Tensor | None:
    return paint_weight(masks) if masks is not None and uses_mask(scoring_loss(reward)) else None


@torch.no_grad()
def painting_states(painter: Painter, targets: torch.Tensor, masks: torch.Tensor | None, spec: EnvSpec, reward: str,
                    strokes: int, seed: int = 0) -> tuple[torch.Tensor, torch.Tensor]:
    """The canvases ``(N, 3, H, W)`` (uint8: a run's states fit in memory) before every bundle
    the ranker chooses (from :data:`~brushbot.agent.placement.shortlist.MAP_UNTIL` of the
    horizon on) of one painting of each target by ``painter``, and each one's step ``(N,)``;
    target-major within a step."""
    settings = paint_settings(strokes, spec, painter.placement)
    sizes = settings["sizes"]
    starts = torch.tensor([0, *sizes[:-1]]).cumsum(0)
    step = (starts // spec.strokes_per_step).clamp(max=spec.max_steps - 1)
    keep = (step.float() / spec.max_steps >= MAP_UNTIL).tolist()
    canvases = []

    def record(t: int, canvas: torch.Tensor) -> None:
        if t < len(sizes) and keep[t]:
            canvases.append((canvas * 255).round().to(torch.uint8))

    if keep[0]:
        canvases.append(torch.full_like(targets, 255, dtype=torch.uint8))
    rollout(painter, targets, spec, reward=reward, masks=masks, seed=seed, on_step=record, **settings)
    steps = step[torch.tensor(keep)].repeat_interleave(len(targets))
    return torch.cat(canvases), steps.to(targets.device)


@torch.no_grad()
def label_states(placement: ShortlistPlacement, canvases: torch.Tensor, steps: torch.Tensor, image: torch.Tensor,
                 targets: torch.Tensor, masks: torch.Tensor | None, spec: EnvSpec, reward: str,
                 batch: int = 8) -> Labelled:
    """Each state's ranker inputs and its proposals' refined gains (``image`` ``(N,)``: the
    target of each canvas; the painting number it is labelled with)."""
    parts = []
    for idx in torch.arange(len(canvases)).split(batch):
        ys, ms = targets[image[idx]], None if masks is None else masks[image[idx]]
        canvas = canvases[idx].float() / 255
        obs = observe(canvas, ys, steps[idx], spec, ms)
        begun = placement.begin(ys, obs[:, 3:6], _weight(reward, ms), spec.obs_size, scoring_loss(reward))
        view = placement.view(begun, canvas, True)
        phi = placement.propose.pixel_features(obs, view)
        gains = placement.propose.rate(phi, view)
        bins, cells = proposal_table(gains)
        g2 = gains.shape[-1] ** 2
        refined = torch.cat([placement.propose.refined_gains(phi, c, k, view)
                             for c, k in zip(cells.split(g2, 1), bins.split(g2, 1), strict=True)], 1)
        # kept on the CPU: a run's states outgrow a device's memory, and are saved from there
        parts.append(tuple(t.cpu() for t in (obs.half(), gains, (bins * g2 + cells).int(), refined, image[idx])))
    return Labelled(*(torch.cat(p) for p in zip(*parts, strict=True)))


def collect(painter: Painter, placement: ShortlistPlacement, targets: torch.Tensor, masks: torch.Tensor | None,
            spec: EnvSpec, reward: str, strokes: int, *, first_painting: int = 0, seed: int = 0, per_batch: int = 8,
            progress: Progress | None = None) -> Labelled:
    """Paint ``targets`` with ``painter`` ``per_batch`` at a time and label, with ``placement``'s
    rounds, every state its ranker chooses in; paintings are numbered from ``first_painting``."""
    out: Labelled | None = None
    for start in range(0, len(targets), per_batch):
        ys = targets[start:start + per_batch]
        ms = None if masks is None else masks[start:start + per_batch]
        canvases, steps = painting_states(painter, ys, ms, spec, reward, strokes, seed=seed + start)
        image = torch.arange(len(ys)).repeat(len(canvases) // len(ys))
        part = label_states(placement, canvases, steps, image, ys, ms, spec, reward)
        part.painting = part.painting + first_painting + start
        out = part if out is None else out.join(part)
        if progress:
            progress(min(start + per_batch, len(targets)), len(targets))
    assert out is not None, "no targets"
    return out
