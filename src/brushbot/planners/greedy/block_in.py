"""Blocking in: on white paper the greedy planner's first strokes paint the subject first.

The bundles' gain maps weight every pixel by the content mask raised to a floor of 0.25, so the
first strokes chase the largest plain errors (hair edges, the background) and a face reads late.
A painter blocks in the subject first. For its first strokes the planner paints for a sharper
mask with no floor (the mask squared: eyes, mouth and the face's masses, where VGG-16 looks
most), then the rest of the painting as before, over what the first strokes laid. Nothing else
changes, so the phase costs what the bundles cost.

Measured on 96 ``faces/train`` (128², 200 strokes, continuous colour; ``benchmarks/
study_blocking_in.py``), against the same planner without the phase: median strokes to MTCNN's
first detection 75 → 60–62.5, faces found by 50 strokes 20 % → 33 %, MSE@200 unchanged. Also
tried and dropped: a search optimiser for the first 50 strokes (one stroke at a time, 48 curved
candidates, exact scores; 29 % found by 50, median 75, 4.7× the time) and fitting them to a
blurred photo (value masses first; 8–15 % found by 50).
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
    gamma: float = 2.0
    """The content mask is raised to this power while blocking in: the most salient parts first."""
    mask_floor: float = 0.0
    """The mask's floor while blocking in (0: pixels the mask leaves out wait for later strokes)."""

    def count(self, strokes: int) -> int:
        """How many of a pass of ``strokes`` are blocked in."""
        return max(0, min(self.strokes, int(strokes * self.share)))

    def weights(self, masks: torch.Tensor) -> torch.Tensor:
        """The mask the first strokes are planned for."""
        return masks.clamp(0, 1) ** self.gamma
