"""How the greedy and policy planners paint bundle by bundle: their settings alone, importable
without torch so that ``brushbot paint`` builds its options without loading it."""

from __future__ import annotations

from dataclasses import dataclass, field

from brushbot.core.options import EXPERT, option


def _mask_floor() -> float:
    from brushbot.objectives.losses import MASK_FLOOR

    return MASK_FLOOR


@dataclass(frozen=True)
class BundleSettings:
    """How a bundle planner paints (``brushbot paint``'s --samples, --late-bundle, --middle-bundle)."""

    samples: int = option(1, "Paint each bundle of strokes N ways and keep the one closest to the photo: N times "
                             "the work, usually a little closer (4: 5 of 6 test photos, by 0.5-6 %).", min=1, max=64,
                          metavar="N", panel=EXPERT)
    """The choice is randomised; the one kept lowers the reward's own loss most."""
    seed: int = field(default=0, metadata={"cli": False})
    late_bundle: int | None = option(None, "Strokes placed together per step from stroke 80 of its 200 on.", min=1,
                                     max=40, metavar="N", panel=EXPERT,
                                     shown="greedy and l2 policy 10, other policies 20; 20 on tiles; trained with 5")
    """From 40 % of the horizon on (None: the placement's own, and over a painted canvas the
    tiles'; ``planners/bundles/rollout.paint_bundles``)."""
    middle_bundle: int | None = option(None, "Strokes placed together per step from stroke 30 until the late "
                                             "bundles.", min=1, max=40, metavar="N", panel=EXPERT,
                                       shown="greedy 2 while blocking in, then 5; l2 policy 5, other policies 10; "
                                             "10 on tiles")
    """From 15 % of the horizon on (None: as ``late_bundle``)."""
    exact: bool = field(default=True, metadata={"cli": False})
    """Score the refined placement's best variants exactly on the canvas from
    ``planners/bundles/rollout.EXACT_FROM`` of the horizon on, i.e. the first stroke (``planners/greedy/exact.py``):
    closer paintings, a little slower."""
    mask_floor: float = field(default_factory=_mask_floor, metadata={"cli": False})
    """The least weight a pixel gets under a content-masked reward (``objectives/losses.paint_weight``)."""
