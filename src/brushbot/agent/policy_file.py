"""Saving and loading trained policies (the actor only, with what is needed to run it)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from brushbot.agent.actor import Actor
from brushbot.agent.observation import EnvSpec
from brushbot.agent.placement import PLACEMENTS
from brushbot.core.atomic import atomic_path
from brushbot.core.brush import Brush
from brushbot.core.errors import FormatError, InputError

FORMAT = "brushbot.policy"
VERSION = 1
#: A gain map's per-bin scale, which the bundled refined policies carry (all ones: the map is its
#: closed-form prior, nothing of it is learned); a file whose scale is not all ones is refused.
PRIOR_SCALE = "propose.prior_scale"


def save_policy(path: str | Path, actor: Actor, spec: EnvSpec, width: int, reward: str,
                meta: dict[str, Any] | None = None) -> None:
    doc = {
        "format": FORMAT, "version": VERSION, "reward": reward,
        "actor": {k: v.detach().cpu().clone() for k, v in actor.state_dict().items()},
        "arch": {"strokes": spec.strokes_per_step, "width": width, "obs_size": spec.obs_size,
                 "use_mask": spec.use_mask, "placement": actor.placement.name},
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


def actor_state(state: dict[str, torch.Tensor], p: Path) -> dict[str, torch.Tensor]:
    """A saved actor's parameters as today's actor holds them: a bundled refined policy's map
    scale (all ones) is not a parameter any more."""
    scale = state.get(PRIOR_SCALE)
    if scale is not None and not bool((scale == 1).all()):
        raise FormatError(f"{p}: its proposal map learned a scale, which this version does not paint with")
    return {k: v for k, v in state.items() if k != PRIOR_SCALE}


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
    placement = arch.get("placement", arch.get("direction"))  # the bundled files name it "direction"
    if placement not in PLACEMENTS:
        raise FormatError(f"{p}: placement {placement!r} is not supported (choose from {', '.join(PLACEMENTS)})")
    spec = EnvSpec(Brush(sp["brush_width"], sp["brush_max_length"]), arch["strokes"], sp["max_steps"],
                   arch["obs_size"], bool(arch.get("use_mask", False)))
    actor = Actor(arch["strokes"], arch["width"], arch["obs_size"], spec.actor_channels,
                  placement=placement, max_length=spec.brush.max_length)
    actor.load_state_dict(actor_state(doc["actor"], p))
    actor.eval()
    return LoadedPolicy(actor, spec, doc["reward"], doc.get("meta", {}))
