"""Saving and loading trained policies (the actor only, with what is needed to run it)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from brushbot.agent.actor import PROPOSING, Actor
from brushbot.agent.observation import EnvSpec
from brushbot.agent.proposals import widen_bins
from brushbot.core.atomic import atomic_path
from brushbot.core.brush import Brush
from brushbot.core.errors import FormatError, InputError

FORMAT = "brushbot.policy"
VERSION = 1


def without_unused_map(actor: Actor) -> Actor:
    """A proposed actor whose map never learned a correction (trained with no regression weight,
    so the correction is still exactly zero) as the same actor with a prior-only map: the same
    actions, without computing at paint time a correction that is zero."""
    if actor.direction not in PROPOSING or not actor.propose.features or actor.propose.learns():
        return actor
    lean = Actor(actor.strokes, actor.local[0].out_channels, actor.obs_size, actor.in_ch, direction=actor.direction,
                 max_length=actor.max_length, map_features=0)
    lean.load_state_dict({k: v for k, v in actor.state_dict().items()
                          if not k.startswith("propose.") or k == "propose.prior_scale"})
    lean.head_strokes = actor.head_strokes
    return lean.train(actor.training)


def save_policy(path: str | Path, actor: Actor, spec: EnvSpec, width: int, reward: str,
                meta: dict[str, Any] | None = None) -> None:
    actor = without_unused_map(actor)
    doc = {
        "format": FORMAT, "version": VERSION, "reward": reward,
        "actor": {k: v.detach().cpu().clone() for k, v in actor.state_dict().items()},
        "arch": {"strokes": spec.strokes_per_step, "width": width, "obs_size": spec.obs_size,
                 "use_mask": spec.use_mask, "direction": actor.direction,
                 **({"map_features": actor.propose.features} if actor.direction in PROPOSING else {}),
                 **({"head_strokes": actor.head_strokes} if actor.head_strokes is not None else {})},
        "spec": {"max_steps": spec.max_steps, "brush_width": spec.brush.width,
                 "brush_max_length": spec.brush.max_length},
        "meta": dict(meta or {}),
    }
    with atomic_path(path, suffix=".pt") as tmp:
        torch.save(doc, tmp)


class LoadedPolicy:
    """A ready-to-run actor and its environment spec."""

    def __init__(self, actor: Actor, spec: EnvSpec, reward: str, meta: dict[str, Any]) -> None:
        self.actor, self.spec, self.reward, self.meta = actor, spec, reward, meta


def load_policy(path: str | Path) -> LoadedPolicy:
    p = Path(path)
    if not p.is_file():
        raise InputError(f"no such policy file: {p}")
    try:
        doc = torch.load(p, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises many types for corrupt files
        raise FormatError(f"{p} is not a readable brushbot policy ({type(exc).__name__})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise FormatError(f"{p} is not a brushbot policy file")
    if doc.get("version") != VERSION:
        raise FormatError(f"{p}: policy version {doc.get('version')} is not supported (expected {VERSION})")
    arch, sp = doc["arch"], doc["spec"]
    spec = EnvSpec(Brush(sp["brush_width"], sp["brush_max_length"]), arch["strokes"], sp["max_steps"],
                   arch["obs_size"], bool(arch.get("use_mask", False)))
    actor = Actor(arch["strokes"], arch["width"], arch["obs_size"], spec.actor_channels,
                  direction=arch.get("direction", "absolute"), max_length=spec.brush.max_length,
                  map_features=arch.get("map_features", 8))
    actor.load_state_dict(widen_bins(doc["actor"]))
    actor.head_strokes = arch.get("head_strokes")
    actor.eval()
    return LoadedPolicy(actor, spec, doc["reward"], doc.get("meta", {}))
