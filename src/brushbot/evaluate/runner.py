"""The evaluation loop: paint a batch of targets with each planner, then replay the strokes and
score the canvases at every checkpoint (quality metrics and face detection), all batched.

A planner is anything with ``plan(targets, strokes, brush, masks=...) -> Plan``; the strokes are
re-rendered from a white canvas with the differentiable rasteriser, so every planner is judged on
the same renderer. Each planner × batch is one shard (``evaluate/chunk.py``): run one after
another in this process, or spread over the workers of a cluster (``cluster/``), each kept in
the run folder as it completes so that a stopped evaluation goes on where it was.
"""

from __future__ import annotations

import numpy as np
import torch

from brushbot import __version__
from brushbot.cluster.engine import serial
from brushbot.cluster.fingerprint import fingerprint
from brushbot.cluster.run import EngineFactory, Progress, Shard, Store, require_all, run_shards
from brushbot.cluster.store import MemoryStore, safe_name
from brushbot.evaluate import feature_distance
from brushbot.evaluate.chunk import PaintTask, TargetTask, compute, uint8
from brushbot.evaluate.result import (  # noqa: F401 - the evaluation's names, as they were imported from here
    HAAR,
    METRICS,
    EvalConfig,
    EvalResult,
    grid_strokes,
    metric_names,
)
from brushbot.evaluate.schedule import checkpoints
from brushbot.planners.base import Planner


def shards(planners: dict[str, Planner], targets: torch.Tensor, cfg: EvalConfig) -> list[Shard]:
    """The targets' features per batch, then every planner × batch; keys carry a fingerprint of
    the planner, the batch's pixels and the config, so a finished shard is reused only for the
    very same work."""
    out = []
    for lo in range(0, len(targets), cfg.batch):
        tgt = targets[lo : lo + cfg.batch]
        pixels = fingerprint(tgt, lo)
        out.append(Shard(f"targets-{lo:06d}-{pixels}", TargetTask(tgt), 0))
        for name, planner in planners.items():
            key = f"{safe_name(name)}-{lo:06d}-{fingerprint(__version__, cfg, planner, pixels)}"
            out.append(Shard(key, PaintTask(name, planner, tgt, lo, cfg), len(tgt)))
    return out


def evaluate(planners: dict[str, Planner], targets: torch.Tensor, names: list[str],
             config: EvalConfig | None = None, progress: Progress | None = None,
             engine: EngineFactory = serial, store: Store | None = None) -> EvalResult:
    """Paint ``targets`` ``(N, 3, H, W)`` with every planner and score them along the way.

    ``engine`` opens where the shards run (default: this process); ``store`` keeps finished
    shards (default: memory only). ``progress(images done, images total)`` counts planner ×
    image over all workers. Raises :class:`~brushbot.cluster.run.ShardsFailed` naming the
    shards that failed twice (the others stay in ``store``)."""
    cfg = config or EvalConfig()
    work = shards(planners, targets, cfg)
    run = run_shards(compute, work, store if store is not None else MemoryStore(), engine, progress)
    require_all(run, "evaluation")
    steps = checkpoints(cfg.strokes, cfg.every, cfg.grid_strokes)
    res = EvalResult(names=list(names), steps=steps, config=cfg, reused_shards=run.reused)
    parts = {s.key: run.results[s.key] for s in work}
    by_planner: dict[str, list[dict[str, np.ndarray]]] = {p: [] for p in planners}
    target_feats = []
    for s in work:
        if isinstance(s.task, PaintTask):
            by_planner[s.task.label].append(parts[s.key])
        else:
            target_feats.append(parts[s.key]["features"])
        res.score_seconds += float(parts[s.key]["score_seconds"])
    for p, chunks in by_planner.items():
        res.curves[p] = {m: np.concatenate([c[f"curve.{m}"] for c in chunks]) for m in metric_names(cfg)}
        grids = [c["grid"] for c in chunks if len(c["grid"])]
        if grids:
            res.grids[p] = np.concatenate(grids)
        res.paint_seconds[p] = float(sum(c["paint_seconds"] for c in chunks))
    res.targets_preview = uint8(targets[: cfg.grid_samples].float())
    tf = np.concatenate(target_feats)
    res.feature_distance = {p: feature_distance.frechet_distance(np.concatenate([c["features"] for c in chunks]), tf)
                            for p, chunks in by_planner.items()}
    return res

