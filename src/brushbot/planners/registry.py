"""The one planner factory: planner names the user can pick, and how to build each.

``brushbot paint`` picks by ``--planner`` (:func:`make_planner`); ``brushbot evaluate`` by a name
per planner (:func:`planner_from_name`: ``greedy[:<reward>]``, ``search[:<reward>]`` or a policy).
"""

from __future__ import annotations

from typing import Any

from brushbot.core.errors import InputError
from brushbot.planners.base import Planner
from brushbot.planners.bundles import BundleSettings

PLANNERS = ("greedy", "policy", "search")
#: Each planner's reward when none is given (a policy's is its own).
DEFAULT_REWARD = {"greedy": "cm-l1", "search": "l2"}
DEFAULT_POLICY = "cm-l1"


def make_planner(name: str, *, reward: str | None = None, policy: str | None = None, seed: int = 0,
                 bundles: BundleSettings | None = None, search: dict[str, Any] | None = None,
                 label: str | None = None) -> Planner:
    """``reward``: the greedy and search planners' loss (None: :data:`DEFAULT_REWARD`);
    ``policy``: the policy planner's bundled name or .pt file; ``bundles``: how the greedy and
    policy planners paint (their seed is ``seed``); ``search``: the search planner's sizes
    (candidates, rounds, ...); ``label``: the planner's name in outputs (default ``name``)."""
    if name not in PLANNERS:
        raise InputError(f"unknown planner {name!r}; choose from {', '.join(PLANNERS)}")
    if name == "policy" and reward is not None:
        raise InputError("--reward applies to the greedy and search planners: a policy paints for its own")
    settings = BundleSettings(**{**vars(bundles or BundleSettings()), "seed": seed})
    if name == "search":
        from brushbot.planners.search import SearchPlanner

        return SearchPlanner(loss=reward or DEFAULT_REWARD[name], seed=seed, name=label or name, **(search or {}))
    if name == "greedy":
        from brushbot.planners.greedy.planner import GreedyPlanner

        return GreedyPlanner(reward or DEFAULT_REWARD[name], settings, name=label or name)
    from brushbot.planners.policy import PolicyPlanner

    return PolicyPlanner.from_name(policy or DEFAULT_POLICY, settings, name=label or name)


def masked_reward(name: str, reward: str | None) -> str | None:
    """The reward a planner paints for with the user's own mask: the cm- form of the same loss
    (a policy paints for its own)."""
    if name == "policy":
        return reward
    base = reward or DEFAULT_REWARD[name]
    return base if base.startswith("cm-") else f"cm-{base}"


def planner_from_name(spec: str, seed: int = 0, **search: Any) -> Planner:
    """A planner from one name: ``greedy`` / ``greedy:<reward>``, ``search`` / ``search:<reward>``
    (``search`` sizes its search by ``search``), or a bundled policy name or .pt file."""
    kind, _, reward = spec.partition(":")
    if kind in ("greedy", "search"):
        return make_planner(kind, reward=reward or None, seed=seed, search=search if kind == "search" else None,
                            label=spec)
    return make_planner("policy", policy=spec, seed=seed, label=spec)
