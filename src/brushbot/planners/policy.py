"""Policy planner: a trained painting network chooses the strokes (fast: no search at paint time)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import torch

from brushbot.agent.policy_file import LoadedPolicy, load_policy
from brushbot.core.brush import Brush
from brushbot.core.errors import InputError
from brushbot.objectives.losses import uses_mask
from brushbot.planners.base import Plan, Progress
from brushbot.planners.bundles import BundleSettings, plan_bundles

#: Names of the policies shipped in weights/policies/.
BUNDLED = ("cm-l1", "l1", "l2", "cm-l2", "gan")


def policy_path(name: str) -> Path:
    """A bundled policy by name, or a path to a policy file."""
    p = Path(name)
    if p.suffix == ".pt" or p.exists():
        if not p.is_file():
            raise InputError(f"no such policy file: {p}")
        return p
    if name not in BUNDLED:
        raise InputError(f"unknown policy {name!r}; bundled: {', '.join(BUNDLED)} (or give a .pt file)")
    from brushbot.perception.weights_path import weights_file

    return weights_file(f"policies/{name}.pt")


@dataclass
class PolicyPlanner:
    policy: LoadedPolicy
    policy_name: str
    settings: BundleSettings = field(default_factory=BundleSettings)
    name: str = "policy"

    @classmethod
    def from_name(cls, policy: str, settings: BundleSettings | None = None, name: str = "policy") -> PolicyPlanner:
        """The bundled ``policy`` by name, or a policy .pt file."""
        return cls(load_policy(policy_path(policy)), policy, settings or BundleSettings(), name)

    @property
    def reward(self) -> str:
        return self.policy.reward

    @property
    def uses_mask(self) -> bool:
        return self.policy.spec.use_mask or uses_mask(self.reward)

    def plan(self, targets: torch.Tensor, strokes: int, brush: Brush, *,
             masks: torch.Tensor | None = None, canvas: torch.Tensor | None = None,
             progress: Progress | None = None, palette: torch.Tensor | None = None) -> Plan:
        """Paint with the policy's own brush and schedule (``brush`` is the one it was trained
        with: the paper's). With ``palette``, strokes the exact round picks (refined placement) are
        painted in the loop in one of its paints; the others keep their fitted colour and the caller
        gives them their paints afterwards."""
        return plan_bundles(self.policy.actor, self.policy.spec, self.reward, self.settings, targets, strokes,
                            masks=masks, canvas=canvas, progress=progress, palette=palette)
