"""A training run on disk: data, masks, checkpoints, CSV log, curves and the exported policy.

Everything lives in one run folder (outside the repository for long runs): ``checkpoint.pt``
(full state, written atomically), ``log.csv``, ``curves.png`` and ``policy.pt`` (the actor alone).
"""

from __future__ import annotations

import csv
import platform
import time
from collections.abc import Callable
from dataclasses import fields
from pathlib import Path

import torch

from brushbot import __version__
from brushbot.agent.policy_file import actor_state, save_policy
from brushbot.core.atomic import atomic_path
from brushbot.core.errors import InputError
from brushbot.learning.config import TrainConfig
from brushbot.learning.data import load_folder
from brushbot.learning.ddpg import Trainer
from brushbot.objectives.losses import uses_mask

LOG_FIELDS = ["updates", "env_steps", "seconds", "reward", "critic_loss", "actor_q", "d_loss", "val_mse_10",
              "val_mse_30", "val_mse_100", "val_mse_200"]


def dataset_masks(images_u8: torch.Tensor, progress: Callable[[int, int], None] | None = None) -> torch.Tensor:
    """Content masks for every training image, computed once and cached by the perception layer."""
    from brushbot.perception.mask_cache import dataset_masks as cached_masks

    return cached_masks(images_u8, progress=progress)


def widen_inputs(state: dict, like: dict) -> dict:
    """Pad first-layer conv weights with zero input channels where ``like`` has more."""
    out = {}
    for k, v in state.items():
        want = like[k]
        if v.ndim == 4 and want.ndim == 4 and v.shape[1] < want.shape[1] and v.shape[0] == want.shape[0]:
            pad = torch.zeros(v.shape[0], want.shape[1] - v.shape[1], *v.shape[2:], dtype=v.dtype)
            v = torch.cat([v, pad], dim=1)
        out[k] = v
    return out


def machine(device: torch.device) -> str:
    """What trained a policy, for its model card: the GPU's name, or the CPU and its threads."""
    if device.type == "cuda":
        return f"{torch.cuda.get_device_name(device)} ({platform.machine()} host)"
    return f"{platform.machine()} {platform.processor() or 'cpu'}, {torch.get_num_threads()} threads"


#: What a run's best policy is chosen by: plain MSE after the longest validated painting.
BEST_BY = "val_mse_200"


class Run:
    """Set up (or resume) a run folder and drive its trainer."""

    def __init__(self, cfg: TrainConfig, data: str | Path, val: str | Path, out: str | Path,
                 resume: bool = False, init_from: str | Path | None = None, limit: int | None = None,
                 val_limit: int | None = None, status: Callable[[str, int, int], None] | None = None) -> None:
        self.out = Path(out)
        self.ckpt = self.out / "checkpoint.pt"
        if resume and not self.ckpt.exists():
            raise InputError(f"nothing to resume: {self.ckpt} does not exist")
        state = torch.load(self.ckpt, map_location="cpu", weights_only=True) if resume else None
        if state is not None:
            # the run's own settings, not this command's, but for where it runs: a run goes on
            # on this command's device, whichever it was on before (a checkpoint holds CPU tensors)
            saved = {**state["config"], "device": cfg.device}
            cfg = TrainConfig(**{k: v for k, v in saved.items() if k in {f.name for f in fields(TrainConfig)}},
                              brush=cfg.brush)
        self.cfg = cfg
        torch.manual_seed(cfg.seed)
        say = status or (lambda *_: None)
        say("loading images", 0, 1)
        images = load_folder(data, cfg.canvas_size, limit=limit,
                             progress=lambda i, n: say("loading images", i, n))
        val_u8 = load_folder(val, 128, limit=val_limit or cfg.val_images,
                             progress=lambda i, n: say("loading validation images", i, n))
        masks = None
        if uses_mask(cfg.reward):
            masks = dataset_masks(images, progress=lambda i, n: say("content masks", i, n))
        val = val_u8.float() / 255
        val_masks = None
        if cfg.spec.use_mask:  # on the CPU, as the training masks: the trainer moves them to its device
            from brushbot.perception.content_mask import content_masks

            val_masks = content_masks(val)
        self.trainer = Trainer(cfg, images, masks, val, val_masks)
        if state is not None:
            self.trainer.load_state_dict(state)
        elif init_from is not None:
            self._init_from(Path(init_from))
        self.out.mkdir(parents=True, exist_ok=True)
        self.started = time.time()

    def _init_from(self, path: Path) -> None:
        """Start from another run's networks (fine-tuning a shared base for a new reward).

        A base trained without the mask channel still fits a mask-observing policy: its first
        convolutions get an extra input channel initialised to zero.
        """
        doc = torch.load(path, map_location="cpu", weights_only=True)
        t = self.trainer
        if doc.get("format") == "brushbot.policy":
            arch = doc.get("arch", {})
            theirs = arch.get("placement", arch.get("direction"))  # the bundled files name it "direction"
            actor = actor_state(doc["actor"], path)
            pairs = [(t.actor, actor), (t.actor_t, actor)]
        else:
            theirs = doc.get("config", {}).get("placement")
            pairs = [(t.actor, doc["actor"]), (t.actor_t, doc["actor_t"]), (t.critic, doc["critic"]),
                     (t.critic_t, doc["critic_t"])]
        if theirs != self.cfg.placement:
            raise InputError(f"--init {path} places strokes with --placement {theirs}; "
                             f"fine-tune it with the same (this run: {self.cfg.placement})")
        for net, state in pairs:
            own = net.state_dict()
            try:
                net.load_state_dict(widen_inputs(state, own))
            except RuntimeError:
                raise InputError(f"--init {path}: its networks do not fit this run's (different sizes or "
                                 "modes)") from None


    # --- files -------------------------------------------------------------------------------
    def checkpoint(self, trainer: Trainer | None = None) -> None:
        t = trainer or self.trainer
        with atomic_path(self.ckpt, suffix=".pt") as tmp:
            torch.save(t.state_dict(), tmp)
        self.export_policy()
        self.write_log()

    def export_policy(self, path: Path | None = None) -> None:
        t = self.trainer
        last = t.history[-1] if t.history else {}
        meta = {"updates": t.updates, "env_steps": t.env_steps, "train_seconds": round(t.elapsed, 1),
                "machine": machine(t.device),
                "brushbot": __version__, "seed": self.cfg.seed,
                **{k: v for k, v in last.items() if k.startswith("val_mse")}}
        save_policy(path or self.out / "policy.pt", t.actor, t.spec, self.cfg.width, self.cfg.reward, meta)

    def keep_if_best(self, stats: dict) -> None:
        """After a validation: the actor as ``best-policy.pt`` when its plain MSE at the longest
        validated painting is the lowest so far (the run's own start included, so a run that
        only made its policy worse keeps the start)."""
        key = BEST_BY
        if key not in stats:
            return
        earlier = [row[key] for row in self.trainer.history[:-1] if key in row]
        if not earlier or stats[key] <= min(earlier):
            self.export_policy(self.out / "best-policy.pt")

    def write_log(self) -> None:
        with atomic_path(self.out / "log.csv", suffix=".csv") as tmp:
            with open(tmp, "w", newline="") as fh:
                w = csv.DictWriter(fh, fieldnames=LOG_FIELDS, extrasaction="ignore")
                w.writeheader()
                for row in self.trainer.history:
                    w.writerow(row)
        try:
            from brushbot.learning.curves import plot_curves

            plot_curves(self.trainer.history, self.out / "curves.png", title=f"{self.cfg.reward} training")
        except ImportError:
            pass

    def train(self, minutes: float | None, max_updates: int | None = None, on_log=None,
              stop: Callable[[], bool] | None = None) -> None:
        seconds = None if minutes is None else minutes * 60.0
        t = self.trainer
        if not t.history:  # a new run: validate where it starts, the mark any later policy must beat
            nothing_yet = dict.fromkeys(LOG_FIELDS, float("nan"))
            t.history.append({**nothing_yet, **t.validate(), "updates": t.updates, "env_steps": t.env_steps,
                              "seconds": 0.0})
            self.keep_if_best(t.history[-1])

        def logged(stats: dict) -> None:
            if not stats.get("partial"):
                self.keep_if_best(stats)
            if on_log:
                on_log(stats)

        try:
            self.trainer.train(seconds=seconds, max_updates=max_updates, on_log=logged,
                               on_checkpoint=self.checkpoint, stop=stop)
        finally:  # also on Ctrl-C: never lose the work done
            self.checkpoint()
