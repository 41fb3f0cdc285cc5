"""What a placement strategy provides: where each stroke of a bundle goes, before and after the
actor's head refines it.

The actor (``agent/actor.py``) is the same network for every strategy: per stroke it reads the
features at a grid cell and of the whole picture and outputs six numbers in [0, 1]. A placement
decides which cells (:meth:`Placement.pick`) and what those numbers mean (:meth:`Placement.place`:
the 6-number action, start point first, see ``planners/actions.py``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import torch
from torch import nn

from brushbot.planners.greedy.exact import ChosenStrokes


@dataclass
class Picks:
    """A bundle's strokes as a placement chose them, before the head: their grid cells ``(B, k)``,
    the point the head's offset moves ``(B, k, 2)`` (canvas units), what else the head is told
    per stroke (``head_inputs`` numbers), and what :meth:`Placement.place` builds on."""

    cells: torch.Tensor
    centre: torch.Tensor
    head_inputs: list[torch.Tensor] = field(default_factory=list)
    turn: torch.Tensor | None = None
    """The picked stroke's direction ``(B, k, 1)`` (a fraction of a full turn) that the head turns."""
    length: torch.Tensor | None = None
    """The picked stroke's length ``(B, k, 1)`` (a fraction of the limit) that the head changes."""
    isophotes: torch.Tensor | None = None
    """The target's isophote directions ``(B, s²)`` (fractions of a turn), for a placement that
    turns strokes relative to the isophote at their middle."""
    chosen: ChosenStrokes | None = None
    """The strokes an exact round chose, with the coverage it measured them by (painted as they
    are when the head is neutral)."""


class Placement(nn.Module):
    """One strategy of placing a bundle's strokes (``planners/greedy/refined.py``, a policy's in
    ``agent/placement/<name>.py``); ``max_length`` (canvas units) is the brush's longest stroke."""

    name: str = ""
    max_length: float
    #: Numbers per stroke the head gets from the placement besides the features.
    head_inputs: int = 0
    #: How far (in cells) the head's offset can move a stroke's point from :attr:`Picks.centre`.
    reach_cells: float = 0.0
    #: Whether a new actor's head starts neutral (a zero output layer: 0.5 = as placed).
    neutral_start: bool = False
    #: Whether it scores its candidates exactly on the canvas at paint time (``planners/greedy/exact.py``).
    exact_round: bool = False
    #: Strokes per bundle at paint time in the middle and late parts of the horizon
    #: (``planners/bundles/rollout.py``: from stroke 30 and 80 of 200); the first bundles keep the trained size.
    paint_bundles: tuple[int, int] = (10, 20)

    def begin(self, targets: torch.Tensor, obs_targets: torch.Tensor, weight: torch.Tensor | None,
              obs_size: int, score_loss: str, palette: torch.Tensor | None = None) -> Any:
        """What a painting of ``targets`` (full size) computes once: handed to :meth:`view`;
        ``palette`` ``(K, 3)``: the paints a placement that scores strokes exactly scores them in."""
        return None

    def view(self, begun: Any, canvas: torch.Tensor, exact: bool) -> Any:
        """What :meth:`pick` reads of a painting at paint time, for the canvas now (None: only
        the observation). ``exact``: score the candidates exactly where the placement can."""
        return begun

    def reads_observation(self, view: Any) -> bool:
        """Whether :meth:`pick` reads the observation's pixels given ``view``."""
        return True

    def finish_sharpness(self, use_mask: bool) -> float | None:
        """The cell-choice sharpness for the finishing half at paint time (None: as trained)."""
        return None

    def pick(self, obs: torch.Tensor, k: int, view: Any, *, generator: torch.Generator | None,
             sharpness: float | torch.Tensor | None, explore: float | torch.Tensor, neutral: bool) -> Picks:
        """The bundle's ``k`` strokes before the head; ``neutral``: the head's output will be
        0.5 everywhere (then nothing need be computed for it)."""
        raise NotImplementedError

    def place(self, raw: torch.Tensor, picks: Picks, obs: torch.Tensor) -> torch.Tensor:
        """The head's sigmoid outputs ``(B, k, 6)`` → actions ``(B, k, 6)``."""
        raise NotImplementedError


def as_placed(placement: Placement, obs: torch.Tensor, k: int, view: Any, *, generator: torch.Generator | None,
              sharpness: float | torch.Tensor | None, explore: float | torch.Tensor
              ) -> tuple[torch.Tensor, torch.Tensor, ChosenStrokes | None]:
    """A bundle's actions ``(B, k, 6)`` as the placement chooses them with a neutral head (its
    numbers all 0.5), the head's (zero) logits, and the exact round's chosen strokes if any."""
    picks = placement.pick(obs, k, view, generator=generator, sharpness=sharpness, explore=explore, neutral=True)
    zeros = obs.new_zeros(obs.shape[0], k, 6)
    if picks.chosen is not None:  # what place() would compute from them, to float rounding
        return picks.chosen.action(placement.max_length), zeros, picks.chosen
    return placement.place(torch.sigmoid(zeros), picks, obs), zeros, None
