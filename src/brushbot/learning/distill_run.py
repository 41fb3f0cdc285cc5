"""A ``brushbot distill`` run: collect and label painting states, train the ranker, save the policy.

Round 1 paints its images with the greedy planner (the map's own picks); each further round paints
new images with the policy trained so far and labels the states it makes (DAgger), and the ranker
is retrained on everything. Each round's labelled states are kept in the run folder
(``states-<round>.pt``), so a run stopped between rounds goes on from its last finished one; within
a round, each batch of paintings is a shard (``learning/distill_shards.py``) kept in ``shards/``
as it completes, painted and labelled on the workers of ``engine`` (this process by default);
``history.json`` and ``curves.png`` hold each epoch's held-out ranking.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path

import torch

from brushbot import __version__
from brushbot.agent.actor import Actor
from brushbot.agent.policy_file import save_policy
from brushbot.cluster.engine import serial
from brushbot.cluster.run import EngineFactory
from brushbot.cluster.store import ShardStore
from brushbot.core.atomic import atomic_path, write_text
from brushbot.core.errors import InputError
from brushbot.core.image_folder import list_images
from brushbot.evaluate.images import load_targets
from brushbot.learning.config import DistillConfig
from brushbot.learning.curves import plot_distill
from brushbot.learning.distill import train_ranker
from brushbot.learning.distill_data import FIELDS, Labelled
from brushbot.learning.distill_shards import PER_SHARD, collect_shards
from brushbot.objectives.losses import uses_mask
from brushbot.planners.greedy.painter import GreedyPainter, greedy_spec

Status = Callable[[str, int, int], None]
#: The actor around the ranker: its head is never trained and stays neutral (a zero output layer).
ACTOR_WIDTH = 16


def shortlist_actor(cfg: DistillConfig) -> Actor:
    """A new shortlist actor (neutral ranker) on ``cfg.device``."""
    spec = greedy_spec(cfg.brush, uses_mask(cfg.reward))
    return Actor(spec.strokes_per_step, ACTOR_WIDTH, spec.obs_size, spec.actor_channels, placement="shortlist",
                 max_length=cfg.brush.max_length).to(cfg.device)


def _load_states(path: Path) -> Labelled:
    doc = torch.load(path, map_location="cpu", weights_only=True)
    return Labelled(*(doc[f] for f in FIELDS))


def run_distill(cfg: DistillConfig, data: Path, out: Path, status: Status | None = None,
                on_epoch: Callable[[dict], None] | None = None, engine: EngineFactory = serial,
                per_shard: int = PER_SHARD) -> Path:
    """Run every round of ``cfg`` on images of ``data``, writing into ``out``, painting and
    labelling ``per_shard`` paintings a shard on ``engine``'s workers; returns the policy's path
    (``out/policy.pt``). Raises :class:`~brushbot.cluster.run.ShardsFailed` when a shard failed
    twice (the finished ones stay in ``out/shards``)."""
    say = status or (lambda *_: None)
    files = list_images(data, cfg.paintings * cfg.rounds)
    if len(files) < cfg.paintings * cfg.rounds:
        raise InputError(f"{data} holds {len(files)} images; {cfg.rounds} rounds of {cfg.paintings} need "
                         f"{cfg.paintings * cfg.rounds}")
    out.mkdir(parents=True, exist_ok=True)
    torch.manual_seed(cfg.seed)
    actor = shortlist_actor(cfg)
    spec = greedy_spec(cfg.brush, uses_mask(cfg.reward))
    history: list[dict] = []
    data_so_far: Labelled | None = None
    started = time.time()
    for r in range(cfg.rounds):
        path = out / f"states-{r + 1}.pt"
        if path.exists():
            part = _load_states(path)
        else:
            chunk = files[r * cfg.paintings:(r + 1) * cfg.paintings]
            say(f"round {r + 1}: loading images", 0, len(chunk))
            targets = load_targets(chunk, 128).to(cfg.device)
            masks = None
            if uses_mask(cfg.reward):
                from brushbot.perception.content_mask import content_masks

                say(f"round {r + 1}: content masks", 0, len(chunk))
                masks = content_masks(targets)
            # round 1: the greedy planner on the policy's own map (its grid), as its ranker starts
            grid = actor.placement.propose.grid
            painter = GreedyPainter(spec.strokes_per_step, cfg.brush, grid).to(cfg.device) if r == 0 else actor
            part = collect_shards(painter, actor.placement, targets, masks, spec, cfg.reward, cfg.strokes,
                                  first_painting=r * cfg.paintings, seed=cfg.seed, engine=engine,
                                  per_shard=per_shard, store=ShardStore(out / "shards"),
                                  progress=lambda i, n, r=r: say(f"round {r + 1}: painting and labelling", i, n))
            with atomic_path(path, suffix=".pt") as tmp:
                torch.save(part.as_dict(), tmp)
        data_so_far = part if data_so_far is None else data_so_far.join(part)
        torch.manual_seed(cfg.seed)
        actor = shortlist_actor(cfg)  # retrained from scratch on everything so far
        rows = train_ranker(actor.placement.ranker, data_so_far, epochs=cfg.epochs, lr=cfg.lr, batch=cfg.batch,
                            seed=cfg.seed, hold_every=cfg.hold_every, on_epoch=on_epoch,
                            progress=lambda i, n, r=r: say(f"round {r + 1}: training the ranker", i, n))
        history += [{"round": r + 1, "states": len(data_so_far), **row} for row in rows]
    policy = out / "policy.pt"
    config = {k: v for k, v in vars(cfg).items() if k != "brush"}
    meta = {"brushbot": __version__, "trainer": "distill", "config": config,
            "states": len(data_so_far) if data_so_far is not None else 0, "minutes": (time.time() - started) / 60,
            "seed": cfg.seed, "history": history}
    save_policy(policy, actor, spec, ACTOR_WIDTH, cfg.reward, meta)
    write_text(out / "history.json", json.dumps(history, indent=1))
    plot_distill(history, out / "curves.png", f"brushbot distill --reward {cfg.reward}")
    return policy
