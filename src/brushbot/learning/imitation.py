"""Imitating the search planner: the learned placement's ranker trained on where the search paints.

States are the canvases before each bundle of paintings made as ``brushbot paint`` paints them,
first by the greedy planner (an untrained ranker), then by the ranker being trained (DAgger: it
learns to recover from its own mistakes). Each state is labelled with the search planner's next
strokes from that canvas, under the same reward (``planners/search.py``), as map proposals
(``agent/proposals/bins.nearest_proposals``). The ranker learns a distribution over every cell ×
bin that puts them first: the mean negative log-likelihood of a state's labels.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import torch
import torch.nn.functional as F

from brushbot.agent.actor import Actor
from brushbot.agent.observation import EnvSpec, observe
from brushbot.agent.proposals.bins import nearest_proposals
from brushbot.agent.rollout import paint_settings, rollout
from brushbot.objectives.losses import paint_weight, scoring_loss, uses_mask
from brushbot.planners.search import SearchPlanner

Progress = Callable[[int, int], None]


@dataclass
class States:
    """Canvases ``(N, 3, H, W)`` uint8 before a bundle, the target each paints (index ``(N,)``),
    the bundle's step counter ``(N,)`` and its size ``(N,)``."""

    canvas: torch.Tensor
    image: torch.Tensor
    step: torch.Tensor
    size: torch.Tensor


@dataclass
class Labelled:
    """What the ranker trains on per state: its observation ``(N, C, s, s)``, the closed-form map
    ``(N, BINS, g, g)`` and the search planner's next strokes as flat map classes ``(N, K)`` (bin ·
    g² + cell), -1 where a bundle was shorter than ``K``."""

    obs: torch.Tensor
    gains: torch.Tensor
    labels: torch.Tensor

    def __len__(self) -> int:
        return len(self.labels)

    def join(self, other: Labelled) -> Labelled:
        k = max(self.labels.shape[1], other.labels.shape[1])
        pad = [F.pad(x.labels, (0, k - x.labels.shape[1]), value=-1) for x in (self, other)]
        return Labelled(torch.cat([self.obs, other.obs]), torch.cat([self.gains, other.gains]), torch.cat(pad))


def _weights(reward: str, masks: torch.Tensor | None) -> torch.Tensor | None:
    return paint_weight(masks) if masks is not None and uses_mask(scoring_loss(reward)) else None


@torch.no_grad()
def collect_states(actor: Actor, targets: torch.Tensor, masks: torch.Tensor | None, spec: EnvSpec, reward: str,
                   strokes: int, seed: int = 0) -> States:
    """The canvas before every bundle of one painting of each target, painted by ``actor`` as
    ``brushbot paint`` paints (its bundle sizes, exact round)."""
    settings = paint_settings(strokes, spec, actor.placement)
    sizes = settings["sizes"]
    canvases = [torch.ones_like(targets)]
    rollout(actor, targets, spec, reward=reward, masks=masks, seed=seed,
            on_step=lambda t, canvas: canvases.append(canvas.clone()) if t < len(sizes) else None, **settings)
    b = len(targets)
    starts = torch.tensor([0, *sizes[:-1]]).cumsum(0)
    step = (starts // spec.strokes_per_step).clamp(max=spec.max_steps - 1)
    return States((torch.cat(canvases) * 255).round().to(torch.uint8), torch.arange(b).repeat(len(sizes)),
                  step.repeat_interleave(b), torch.tensor(sizes).repeat_interleave(b))


@torch.no_grad()
def label_states(states: States, targets: torch.Tensor, masks: torch.Tensor | None, spec: EnvSpec,
                 search: SearchPlanner, most: int = 5, batch: int = 32,
                 progress: Progress | None = None) -> torch.Tensor:
    """The search planner's next strokes from each state (as many as its bundle, at most
    ``most``: the first are the ones it rates best now) as flat map classes ``(N, K)`` (bin · g² +
    cell), -1 where a bundle was shorter than ``K``."""
    g = spec.obs_size // 4
    k_max = min(int(states.size.max()), most)
    labels = torch.full((len(states.size), k_max), -1, dtype=torch.long)
    order = torch.argsort(states.size, stable=True)  # bundles of one size searched together
    done = 0
    for chunk in order.split(batch):
        for k in states.size[chunk].unique().tolist():
            idx = chunk[states.size[chunk] == k]
            n = min(k, most)
            ms = None if masks is None else masks[states.image[idx]]
            ctrl = search.plan(targets[states.image[idx]], n, spec.brush, masks=ms,
                               canvas=states.canvas[idx].float() / 255).ctrl
            cells, bins = nearest_proposals(ctrl, g, spec.brush.max_length)
            labels[idx, :n] = bins * g * g + cells
            done += len(idx)
            if progress:
                progress(done, len(states.size))
    return labels


@torch.no_grad()
def ranker_inputs(states: States, actor: Actor, targets: torch.Tensor, masks: torch.Tensor | None, spec: EnvSpec,
                  reward: str, batch: int = 64) -> tuple[torch.Tensor, torch.Tensor]:
    """What the ranker reads in each state, as it reads it when painting: the observation
    ``(N, C, s, s)`` and the closed-form map of the canvas ``(N, BINS, g, g)``."""
    placement = actor.placement
    obs, gains = [], []
    for idx in torch.arange(len(states.size)).split(batch):
        ys, ms = targets[states.image[idx]], None if masks is None else masks[states.image[idx]]
        canvas = states.canvas[idx].float() / 255
        o = observe(canvas, ys, states.step[idx], spec, ms)
        begun = placement.begin(ys, o[:, 3:6], _weights(reward, ms), spec.obs_size, scoring_loss(reward))
        view = placement.view(begun, canvas, False)
        gains.append(placement.propose.rate(placement.propose.pixel_features(o, view), view))
        obs.append(o)
    return torch.cat(obs), torch.cat(gains)


def ranking_loss(logits: torch.Tensor, labels: torch.Tensor) -> torch.Tensor:
    """Mean negative log-probability of each state's labelled classes under the softmax over
    every cell × bin (``logits`` ``(B, BINS, g, g)``, ``labels`` ``(B, K)``, -1 ignored)."""
    logp = logits.flatten(1).log_softmax(1)
    valid = labels >= 0
    picked = logp.gather(1, labels.clamp_min(0))
    return -(picked * valid).sum() / valid.sum().clamp_min(1)


def train_ranker(actor: Actor, data: Labelled, epochs: int, lr: float, batch: int = 64, seed: int = 0,
                 progress: Progress | None = None) -> list[float]:
    """Train the actor's ranker on ``data``; returns the mean loss of each epoch."""
    ranker = actor.placement.ranker
    opt = torch.optim.Adam(ranker.parameters(), lr=lr)
    gen = torch.Generator().manual_seed(seed)
    ranker.train()
    history = []
    steps = epochs * ((len(data) + batch - 1) // batch)
    done = 0
    for _ in range(epochs):
        total, count = 0.0, 0
        for idx in torch.randperm(len(data), generator=gen).split(batch):
            loss = ranking_loss(ranker(data.obs[idx], data.gains[idx]), data.labels[idx])
            opt.zero_grad()
            loss.backward()
            opt.step()
            total, count = total + float(loss.detach()) * len(idx), count + len(idx)
            done += 1
            if progress:
                progress(done, steps)
        history.append(total / count)
    ranker.eval()
    return history
