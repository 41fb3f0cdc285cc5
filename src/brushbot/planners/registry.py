"""The one planner factory: planner names the user can pick, and how to build each.

``brushbot paint`` picks by ``--planner`` (:func:`make_planner`); ``brushbot evaluate`` by a name
per planner (:func:`planner_from_name`: ``greedy[:<reward>]``, ``search[:<reward>]`` or a policy).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from brushbot.core.errors import InputError
from brushbot.core.options import option
from brushbot.planners.bundle_settings import BundleSettings

if TYPE_CHECKING:
    from brushbot.planners.base import Planner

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


def _pixel_losses() -> tuple[str, ...]:
    from brushbot.objectives.losses import pixel_losses

    return pixel_losses()


@dataclass(frozen=True)
class PlannerChoice:
    """Which planner paints a photo, for which loss: ``brushbot paint``'s planner options."""

    planner: str | None = option(None, "greedy: closed-form strokes refined by exact scores, no training; policy: "
                                       "a trained network; search: many random candidates per stroke (slow).",
                                 choices=PLANNERS, shown="policy when --policy is given, else greedy")
    policy: str | None = option(None, "Policy planner: a bundled policy (cm-l1, l1, l2, cm-l2, gan) or a .pt file.",
                                metavar="NAME|FILE.pt", shown=DEFAULT_POLICY)
    reward: str | None = option(None, "Greedy and search planners: the loss each stroke lowers most (cm-: weighted "
                                      "by the content mask).", choices=_pixel_losses,
                                shown=", ".join(f"{r} for {p}" for p, r in DEFAULT_REWARD.items()))

    @property
    def name(self) -> str:
        return self.planner or ("policy" if self.policy is not None else "greedy")

    def make(self, bundles: BundleSettings, *, seed: int = 0, masked: bool = False) -> Planner:
        """The planner (``bundles``: how the greedy and policy planners paint). ``masked``: the user
        gave a mask, so the greedy and search planners paint for the cm- form of their loss."""
        name, reward = self.name, self.reward
        if self.policy is not None and name != "policy":
            raise InputError(f"--policy applies to the policy planner, not --planner {name}")
        if bundles.samples > 1 and name == "search":
            raise InputError("--samples applies to the greedy and policy planners (the search planner already "
                             "picks the best of many candidates per stroke)")
        if (bundles.late_bundle is not None or bundles.middle_bundle is not None) and name == "search":
            raise InputError("--late-bundle and --middle-bundle apply to the greedy and policy planners")
        if masked and name != "policy":
            base = reward or DEFAULT_REWARD[name]
            reward = base if base.startswith("cm-") else f"cm-{base}"  # a mask weights the same loss
        plan = make_planner(name, reward=reward, policy=self.policy, seed=seed, bundles=bundles)
        if masked and not plan.uses_mask:
            raise InputError(f"--mask needs a policy that reads a content mask (cm-l1, cm-l2); {plan.policy_name} "
                             "does not")
        return plan


def planner_from_name(spec: str, seed: int = 0, **search: Any) -> Planner:
    """A planner from one name: ``greedy`` / ``greedy:<reward>``, ``search`` / ``search:<reward>``
    (``search`` sizes its search by ``search``), or a bundled policy name or .pt file."""
    kind, _, reward = spec.partition(":")
    if kind in ("greedy", "search"):
        return make_planner(kind, reward=reward or None, seed=seed, search=search if kind == "search" else None,
                            label=spec)
    return make_planner("policy", policy=spec, seed=seed, label=spec)
