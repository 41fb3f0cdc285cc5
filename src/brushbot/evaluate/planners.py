"""Turning ``--policies`` names into planners.

``search`` / ``search:<loss>`` is the greedy search planner (its size settable, for quick runs);
any other name is a learned policy — a bundled name (cm-l1, l1, l2, cm-l2, gan) or a policy .pt
file — built by the planners layer's registry.
"""

from __future__ import annotations

from typing import Any

from brushbot.core.errors import InputError
from brushbot.planners.base import Planner


def make_planner(name: str, seed: int = 0, **search_options: Any) -> Planner:
    if name == "search" or name.startswith("search:"):
        from brushbot.planners.search import SearchPlanner

        loss = name.split(":", 1)[1] if ":" in name else "l2"
        return SearchPlanner(loss=loss, seed=seed, name=name, **search_options)
    from brushbot.planners.registry import make_planner as registry_planner

    try:
        return registry_planner("policy", policy=name, seed=seed)
    except ModuleNotFoundError as exc:  # a build without the policy planner
        raise InputError(f"policy {name!r} is not available in this build ({exc.name} missing); "
                         "use search or search:<loss>") from None
