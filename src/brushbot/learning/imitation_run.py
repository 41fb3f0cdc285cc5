"""An imitation run on disk: rounds of painting, search labels and ranker training, then the policy.

Everything lives in one run folder: ``labels-<round>.pt`` (each round's states and the search
planner's labels, written atomically as a round's labelling ends: a run started again over the
same folder reuses them, the slow part), ``log.csv``, ``policy.pt`` (the actor after the last
round) and ``best-policy.pt`` (the one whose validation MSE at 200 strokes was lowest, the
untrained start — the greedy planner — included).
"""

from __future__ import annotations

import csv
import platform
import time
from collections.abc import Callable
from pathlib import Path

import torch

from brushbot import __version__
from brushbot.agent.actor import Actor
from brushbot.agent.policy_file import save_policy
from brushbot.agent.rollout import mse_curve, paint_settings
from brushbot.core.atomic import atomic_path
from brushbot.learning.config import ImitationConfig
from brushbot.learning.data import load_folder
from brushbot.learning.imitation import Labelled, States, collect_states, label_states, ranker_inputs, train_ranker
from brushbot.objectives.losses import uses_mask
from brushbot.planners.search import SearchPlanner

Status = Callable[[str, int, int], None]
LOG_FIELDS = ["round", "states", "train_loss", "seconds", "val_mse_30", "val_mse_50", "val_mse_100", "val_mse_200"]
#: Paintings of a round painted (and their states searched) together.
CHUNK = 8
#: What a run keeps as its best policy: plain MSE after the whole validation painting.
BEST_BY = "val_mse_200"


def new_actor(cfg: ImitationConfig) -> Actor:
    """A learned-placement actor whose head stays neutral: the ranker is all it learns."""
    spec = cfg.spec
    return Actor(spec.strokes_per_step, 16, spec.obs_size, spec.actor_channels, placement="learned",
                 max_length=spec.brush.max_length)


class ImitationRun:
    """Set up an imitation run in ``cfg.output`` and drive its rounds."""

    def __init__(self, cfg: ImitationConfig, status: Status | None = None) -> None:
        self.cfg, self.out = cfg, Path(cfg.output)
        self.say = status or (lambda *_: None)
        torch.manual_seed(cfg.seed)
        need = cfg.rounds * cfg.paintings
        images = load_folder(cfg.data, 128, progress=lambda i, n: self.say("loading images", i, n))
        if len(images) < need:
            from brushbot.core.errors import InputError

            raise InputError(f"{cfg.data} holds {len(images)} images; {cfg.rounds} rounds of "
                             f"{cfg.paintings} paintings need {need}")
        order = torch.randperm(len(images), generator=torch.Generator().manual_seed(cfg.seed))[:need]
        self.targets = images[order].float() / 255
        self.val = load_folder(cfg.val, 128, limit=cfg.val_images,
                               progress=lambda i, n: self.say("loading validation images", i, n)).float() / 255
        self.masks = self.val_masks = None
        if uses_mask(cfg.reward):
            from brushbot.perception.content_mask import content_masks
            from brushbot.perception.mask_cache import dataset_masks

            self.masks = dataset_masks((self.targets * 255).round().to(torch.uint8),
                                       progress=lambda i, n: self.say("content masks", i, n))
            self.val_masks = content_masks(self.val)
        self.actor = new_actor(cfg)
        self.history: list[dict] = []
        self.out.mkdir(parents=True, exist_ok=True)

    def validate(self) -> dict[str, float]:
        """Plain MSE of the validation images after 30/50/100/200 strokes, painted as ``brushbot
        paint`` paints."""
        spec = self.cfg.spec
        curve = mse_curve(self.actor, self.val, spec, (30, 50, 100, 200), reward=self.cfg.reward,
                          masks=self.val_masks, **paint_settings(200, spec, self.actor.placement))
        return {f"val_mse_{n}": v for n, v in curve.items()}

    def labels(self, r: int) -> tuple[States, torch.Tensor]:
        """Round ``r``'s states, painted by the ranker as it is now, and their search labels (read
        back from the run folder when an earlier start of the run labelled them)."""
        path = self.out / f"labels-{r}.pt"
        if path.exists():
            doc = torch.load(path, map_location="cpu", weights_only=True)
            return States(**doc["states"]), doc["labels"]
        cfg, spec = self.cfg, self.cfg.spec
        first = r * cfg.paintings
        parts: list[tuple[States, torch.Tensor]] = []
        end = first + cfg.paintings
        for i in range(first, end, CHUNK):
            self.say(f"round {r + 1}: painting and searching", i - first, cfg.paintings)
            ys = self.targets[i:min(i + CHUNK, end)]
            ms = None if self.masks is None else self.masks[i:min(i + CHUNK, end)]
            states = collect_states(self.actor, ys, ms, spec, cfg.reward, 200, seed=cfg.seed + i)
            search = SearchPlanner(cfg.reward, seed=cfg.seed + i)
            labels = label_states(states, ys, ms, spec, search, most=cfg.labels)
            states.image += i
            parts.append((states, labels))
        self.say(f"round {r + 1}: painting and searching", cfg.paintings, cfg.paintings)
        states = States(*(torch.cat([getattr(s, f) for s, _ in parts]) for f in ("canvas", "image", "step", "size")))
        labels = torch.cat([lab for _, lab in parts])
        with atomic_path(path, suffix=".pt") as tmp:
            torch.save({"states": vars(states), "labels": labels}, tmp)
        return states, labels

    def run(self) -> None:
        cfg = self.cfg
        started = time.time()
        self.say("validating the start", 0, 1)
        self.log({"round": 0, "states": 0, "seconds": 0.0, **self.validate()})
        data: Labelled | None = None
        for r in range(cfg.rounds):
            states, labels = self.labels(r)
            inputs = ranker_inputs(states, self.actor, self.targets, self.masks, cfg.spec, cfg.reward)
            part = Labelled(*inputs, labels)
            data = part if data is None else data.join(part)
            losses = []
            for e in range(cfg.epochs):
                self.say(f"round {r + 1}: training", e, cfg.epochs)
                lr = cfg.lr * (0.5 if e >= 0.6 * cfg.epochs else 1.0)
                losses += train_ranker(self.actor, data, 1, lr, cfg.batch, seed=cfg.seed + 1000 * r + e)
            self.say(f"round {r + 1}: validating", 0, 1)
            self.log({"round": r + 1, "states": len(data), "train_loss": losses[-1],
                      "seconds": round(time.time() - started, 1), **self.validate()})

    def log(self, row: dict) -> None:
        """Record a round's figures; write the policy (and the best one so far) and the log."""
        self.history.append(row)
        meta = {"trained": "imitation of the search planner", "rounds": row["round"], "states": row["states"],
                "train_seconds": row["seconds"], "brushbot": __version__, "seed": self.cfg.seed,
                "machine": f"{platform.machine()} {platform.processor() or 'cpu'}, {torch.get_num_threads()} threads",
                **{k: v for k, v in row.items() if k.startswith("val_mse")}}
        spec = self.cfg.spec
        save_policy(self.out / "policy.pt", self.actor, spec, 16, self.cfg.reward, meta)
        if row[BEST_BY] <= min(h[BEST_BY] for h in self.history):
            save_policy(self.out / "best-policy.pt", self.actor, spec, 16, self.cfg.reward, meta)
        with atomic_path(self.out / "log.csv", suffix=".csv") as tmp:
            with open(tmp, "w", newline="") as fh:
                w = csv.DictWriter(fh, fieldnames=LOG_FIELDS, extrasaction="ignore")
                w.writeheader()
                w.writerows(self.history)
