"""Collecting a round's labelled states as shards: each batch of paintings is painted and its
states labelled on whichever worker takes it (``cluster/``), kept in the run folder as it
completes, and joined in painting order: the states :func:`~brushbot.learning.distill_data.collect`
makes in one process, each batch seeded as it seeds it (``seed`` + the batch's offset).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from brushbot import __version__
from brushbot.agent.observation import EnvSpec
from brushbot.agent.placement.shortlist import ShortlistPlacement
from brushbot.cluster.engine import serial
from brushbot.cluster.fingerprint import fingerprint
from brushbot.cluster.run import EngineFactory, Progress, Shard, Store, require_all, run_shards
from brushbot.cluster.store import MemoryStore
from brushbot.learning.distill_data import FIELDS, Labelled, collect
from brushbot.planners.bundles.rollout import Painter

#: Paintings per shard (and per painted batch, as ``collect`` paints them).
PER_SHARD = 8


@dataclass(frozen=True)
class CollectTask:
    """One batch of paintings to paint and label: ``targets`` are paintings ``first`` on, the
    batch's rollouts seeded by ``seed``."""

    painter: Painter
    placement: ShortlistPlacement
    targets: torch.Tensor
    masks: torch.Tensor | None
    spec: EnvSpec
    reward: str
    strokes: int
    first: int
    seed: int

    def compute(self) -> dict[str, np.ndarray]:
        part = collect(self.painter, self.placement, self.targets, self.masks, self.spec, self.reward, self.strokes,
                       first_painting=self.first, seed=self.seed, per_batch=len(self.targets))
        return {f: t.cpu().numpy() for f, t in part.as_dict().items()}


def compute(task: CollectTask) -> dict[str, np.ndarray]:
    """The shard function the engines run (module level: workers import it)."""
    return task.compute()


def collect_shards(painter: Painter, placement: ShortlistPlacement, targets: torch.Tensor, masks: torch.Tensor | None,
                   spec: EnvSpec, reward: str, strokes: int, *, first_painting: int = 0, seed: int = 0,
                   per_shard: int = PER_SHARD, engine: EngineFactory = serial, store: Store | None = None,
                   progress: Progress | None = None) -> Labelled:
    """``collect(..., per_batch=per_shard)``'s states, one shard per batch of ``per_shard``
    paintings on ``engine``; finished shards are taken from ``store``. ``progress(paintings
    done, total)``. Raises :class:`~brushbot.cluster.run.ShardsFailed` when a shard failed twice."""
    shards = []
    for start in range(0, len(targets), per_shard):
        ys = targets[start:start + per_shard]
        ms = None if masks is None else masks[start:start + per_shard]
        task = CollectTask(painter, placement, ys, ms, spec, reward, strokes, first_painting + start, seed + start)
        key = f"states-{task.first:06d}-{fingerprint(__version__, task)}"
        shards.append(Shard(key, task, len(ys)))
    run = run_shards(compute, shards, store if store is not None else MemoryStore(), engine, progress)
    require_all(run, "labelling")
    parts = [Labelled(*(torch.from_numpy(run.results[s.key][f]) for f in FIELDS)) for s in shards]
    out = parts[0]
    for part in parts[1:]:
        out = out.join(part)
    return out
