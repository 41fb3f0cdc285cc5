"""Where a stroke's position gets decided: one placement strategy per file, behind one interface.

- ``base.py``: the interface (:class:`~brushbot.planners.placement.Placement`): ``pick`` chooses
  a bundle's cells and base strokes, ``place`` turns the head's six numbers into actions;
- ``refined.py``: closed-form proposals refined by local rounds (the greedy planner, and the
  bundled cm-l1 policy);
- ``shortlist.py``: the refined placement's rounds over the proposals a learned ranker
  shortlists (the bundled l2, cm-l2 and l1 policies);
- ``structure.py``: error-drawn cells, strokes turned relative to the target's isophotes (the
  bundled gan policy).
"""

from __future__ import annotations

from brushbot.agent.placement.shortlist import ShortlistPlacement
from brushbot.agent.placement.structure import StructurePlacement
from brushbot.planners.greedy.refined import RefinedPlacement
from brushbot.planners.placement import Placement

#: Placement name → how to build it from the grid and the brush's longest stroke.
PLACEMENTS = {
    "refined": lambda grid, max_length: RefinedPlacement(grid, max_length),
    "shortlist": lambda grid, max_length: ShortlistPlacement(grid, max_length),
    "structure": lambda grid, max_length: StructurePlacement(max_length),
}


def make_placement(name: str, grid: int, max_length: float) -> Placement:
    if name not in PLACEMENTS:
        raise ValueError(f"unknown placement {name!r}; choose from {', '.join(PLACEMENTS)}")
    return PLACEMENTS[name](grid, max_length)
