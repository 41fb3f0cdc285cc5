"""The compiled job: a flat list of steps (brush-tip targets with joint angles), grouped in units.

A unit is the smallest piece that can be redone after a fault: one stroke, one dip, one clean,
one prompt, one park. Resuming mid-stroke continues from the last acknowledged waypoint.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: Step kinds. ``prompt`` asks the human to fill a pot and sends nothing to the arm.
KINDS = ("travel", "down", "paint", "up", "dip", "clean", "park", "prompt")


@dataclass(frozen=True)
class Step:
    kind: str
    tip: tuple[float, float, float]
    speed: float  # deg/s of the joint that moves most
    unit: int


@dataclass(frozen=True)
class Unit:
    kind: str  # stroke | dip | clean | prompt | park
    start: int  # first step index
    end: int  # one past the last step
    stroke: int = -1  # index into the painting (paint order of the file) for stroke units
    color: int = -1
    pot: int = -1
    length_mm: float = 0.0


@dataclass
class Plan:
    steps: list[Step]
    units: list[Unit]
    servo: np.ndarray  # (S, 6) joint angles of every step (NaN rows for prompts)
    order: list[int]  # stroke indices in execution order
    colors: list[str]  # hex per palette index used by the plan
    shares: list[float]
    stats: dict[str, dict[int, int]] = field(default_factory=dict)  # dips/cleans/strokes per colour

    def unit_of(self, step: int) -> Unit:
        return self.units[self.steps[step].unit]
