"""Blocking in: on white paper the greedy planner's first strokes paint the subject first.

The bundles' gain maps weight every pixel by the content mask raised to a floor of 0.25, so the
first strokes chase the largest plain errors (hair edges, the background) and a face reads late.
A painter blocks in the subject first. For its first strokes the planner paints for a sharper
mask with no floor (the mask to the power 2.5: eyes, mouth and the face's masses, where VGG-16
looks most), in smaller bundles from its stroke 30, then the rest of the painting as before,
over what the first strokes laid.

On the first 200 ``faces/val`` (128², 200 strokes, continuous colour; docs/RESULTS.md,
``benchmarks/study_blocking_in.py``), against the same planner without the phase: faces found by
50 strokes 35.0 % against 20.0 %, median first detection 60 against 70, MSE@200 0.98 ×; 1.34 ×
the time at 128², 1.04 × on the 512-px paint. Chosen on ``faces/train`` pilots; also tried and
dropped there: the mask squared with bundles of 5 (33 % by 50, median 60), powers 1.5 and 3, a
search optimiser for the first 50 strokes (48 curved candidates a stroke, exact scores; 29 %,
median 75, 4.7 × the time), a blurred photo as their target (value masses first; 8–15 %), MTCNN's
landmarks or face box raised in the phase's mask (medians 55–60 against 55), each bundle painted
three ways with the best kept (median 65), no exact round (65) and bundles of 1 (55).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch


@dataclass(frozen=True)
class BlockIn:
    """The first strokes' mask schedule (``strokes = 0``: none; the mask as every later stroke sees it)."""

    strokes: int = 100
    """Strokes of the blocking-in phase at most ..."""
    share: float = 0.5
    """... and at most this share of a pass, so a short painting still covers its background."""
    gamma: float = 2.5
    """The content mask is raised to this power while blocking in: the most salient parts first."""
    mask_floor: float = 0.0
    """The mask's floor while blocking in (0: pixels the mask leaves out wait for later strokes)."""
    middle_bundle: int = 2
    """Strokes placed together from stroke 30 of the phase on: fewer at a time, so each lands on
    what the ones before it left (the bundles' own is 5)."""

    def count(self, strokes: int) -> int:
        """How many of a pass of ``strokes`` are blocked in."""
        return max(0, min(self.strokes, int(strokes * self.share)))

    def weights(self, masks: torch.Tensor) -> torch.Tensor:
        """The mask the first strokes are planned for."""
        return masks.clamp(0, 1) ** self.gamma
