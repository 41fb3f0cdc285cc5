"""Refined placement: the gain map's best strokes, moved to their best neighbours, then the head.

The gain map (``planners/greedy/proposals/gain_map.py``) rates a few straight strokes centred on every grid
cell in closed form; the bundle takes the best-rated ones, never two that overlap
(``proposals/selection.py``); the local rounds move, turn and resize each pick to its best nearby
stroke, the last round scored exactly on the canvas at paint time (``proposals/local_rounds.py``).
The head, told which stroke was proposed and how the rounds changed it, then moves its middle
(±:data:`REACH_CELLS`), turns, lengthens and bends it, all 0.5 = as proposed; it starts at
exactly that (a zero output layer), so an untrained refined actor paints the map's strokes: the
greedy planner.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

from brushbot.planners.actions import chord_on_paper
from brushbot.planners.cells import cell_centres
from brushbot.planners.greedy.proposals.bins import ANGLES, HEAD_BINS, bin_turn_length, head_bins
from brushbot.planners.greedy.proposals.gain_map import GainMap
from brushbot.planners.greedy.proposals.painting import CanvasView, TargetFeatures
from brushbot.planners.greedy.proposals.selection import select_proposals
from brushbot.planners.placement import Picks, Placement

#: How far (in cells) the head can move a proposed stroke's middle.
REACH_CELLS = 1.5


class RefinedPlacement(Placement):
    """Closed-form proposals and local rounds; the head refines each pick (0.5 = as picked)."""

    name = "refined"
    #: the proposal's bin one-hot, and its local rounds' shift (cells, 2), turn (bins) and length
    head_inputs = HEAD_BINS + 4
    reach_cells = REACH_CELLS
    neutral_start = True
    exact_round = True
    #: Smaller bundles than the structure placement's: each pick is refined alone, and a bundle's
    #: picks are chosen at once from one map. 32 faces/val, cm-l1 (l2), against bundles of 10 and 20:
    #: MSE 9.6 % (9.4 %) lower at 50 strokes, 8.9 % (9.3 %) at 100, 1.3 % (2.2 %) at 200, in 13 %
    #: more time (0.188 against 0.166 s a painting of 200 strokes at 128², two threads). The
    #: structure policies paint worse so (cm-l2 +11 %, l1 +6 % at 200).
    paint_bundles = (5, 10)

    def __init__(self, grid: int, max_length: float, brush_width: float = 0.05) -> None:
        super().__init__()
        self.max_length = max_length
        self.propose = GainMap(grid, max_length, brush_width)

    def begin(self, targets, obs_targets, weight, obs_size, score_loss, palette=None) -> TargetFeatures:
        """The painting's target-only features at full resolution."""
        return TargetFeatures(targets, weight, obs_size, score_loss, palette)

    def view(self, begun: TargetFeatures, canvas: torch.Tensor, exact: bool) -> CanvasView:
        return begun.at(canvas, exact)

    def reads_observation(self, view: CanvasView | None) -> bool:
        return view is None

    def pick(self, obs, k, view, *, generator, sharpness, explore, neutral) -> Picks:
        g = self.propose.grid
        phi = self.propose.pixel_features(obs, view)
        gains = self.propose.rate(phi, view).detach()
        cells, bins = select_proposals(gains, k, explore=explore, generator=generator, max_length=self.max_length)
        base_turn, _ = bin_turn_length(bins)
        centre, turn, length, chosen = self.propose.refine(phi, cells, bins, view)
        inputs = []
        if not neutral:
            shift = (centre - cell_centres(g, str(obs.device))[cells]) * g
            twist = torch.remainder(turn - base_turn + 0.5, 1.0) - 0.5  # a turn fraction
            inputs = [F.one_hot(head_bins(bins), HEAD_BINS).to(obs.dtype),
                      torch.cat([shift, twist * (2 * ANGLES), length], -1)]
        return Picks(cells, centre, inputs, turn=turn, length=length, chosen=chosen)

    def place(self, raw, picks, obs):
        g = self.propose.grid
        point = (picks.centre + (raw[..., :2] - 0.5) * (2 * self.reach_cells / g)).clamp(0.0, 1.0)
        turn = torch.remainder(raw[..., 2:3] - 0.5 + picks.turn, 1.0)
        length = (picks.length + raw[..., 3:4] - 0.5).clamp(0.0, 1.0)
        theta = turn * (2 * torch.pi)
        half = length * (self.max_length / 2)
        unit = torch.cat([theta.cos(), theta.sin()], -1)
        start, chord = chord_on_paper(point, unit, half)  # paint the part on the paper, as the map rated it
        return torch.cat([start, turn, chord / self.max_length, raw[..., 4:]], -1)
