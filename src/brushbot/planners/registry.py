"""Planner names the user can pick, and how to build each."""

from __future__ import annotations

from brushbot.core.errors import InputError
from brushbot.planners.base import Planner

PLANNERS = ("policy", "search")


def make_planner(name: str, *, reward: str = "l2", policy: str | None = None, seed: int = 0,
                 samples: int = 1, late_bundle: int | None = None, middle_bundle: int | None = None,
                 exact: bool = True) -> Planner:
    """``late_bundle``, ``middle_bundle``: the policy planner's strokes per bundle late and in the
    middle of its trained horizon (None: its defaults, :data:`~brushbot.agent.rollout.LATE_BUNDLE`
    and ``MIDDLE_BUNDLE``); ``exact``: whether it scores the fine round exactly
    (``agent/exact.py``)."""
    if name == "search":
        from brushbot.planners.search import SearchPlanner

        return SearchPlanner(loss=reward if reward != "gan" else "l2", seed=seed)
    if name == "policy":
        from brushbot.planners.policy import PolicyPlanner

        planner = PolicyPlanner.from_name(policy or "cm-l1", samples=samples, seed=seed)
        if late_bundle is not None:
            planner.late_bundle = late_bundle
        if middle_bundle is not None:
            planner.middle_bundle = middle_bundle
        planner.exact = exact
        return planner
    raise InputError(f"unknown planner {name!r}; choose from {', '.join(PLANNERS)}")
