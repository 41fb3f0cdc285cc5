"""The compiled job: a flat list of steps (brush-tip targets with joint angles), grouped in units.

A unit is the smallest piece that can be redone after a fault: one stroke, one dip, one clean,
one prompt (a paint to mix, a pot to swap or a brush to change), one park. Resuming mid-stroke
continues from the last acknowledged waypoint.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from brushbot.robot.calibration import BrushTool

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
    brush: int = 0  #: index into ``Plan.brushes``: the brush in the gripper during this unit

    @property
    def brush_change(self) -> bool:
        """A prompt with no pot asks for the next brush (``brush`` is the one to put in)."""
        return self.kind == "prompt" and self.pot < 0


@dataclass(frozen=True)
class Prompt:
    """What the human is asked at a prompt or brush unit (all of them are listed before a run).

    ``mix``: mix ``ml`` of the paint (``recipe`` from base tubes) into a clean pot; ``restore``:
    put the pot set aside earlier back in its place; ``brush``: put the ``brush_mm`` brush in the
    gripper. ``previous`` is the paint the pot held, ``keep`` whether it is needed again (set the
    pot aside, covered) or not (empty and rinse it).
    """

    kind: str  # mix | restore | brush
    unit: int
    color: int = -1
    pot: int = -1
    ml: float = 0.0
    recipe: str = ""
    previous: int = -1
    keep: bool = False
    brush_mm: float = 0.0


@dataclass(frozen=True)
class Start:
    """Where a compiled job begins when it continues one painted before (a replan): the strokes
    of the file already painted, what each pot holds, which paints were mixed, the brush in the
    gripper and where its tip is. Journaled, so a resumed job compiles exactly the same plan."""

    painted: int  #: the file's first ``painted`` strokes are on the sheet; compile the rest
    pots: tuple[int, ...]  #: colour per pot (-1 empty)
    mixed: tuple[int, ...]  #: every colour mixed so far (in a pot or set aside)
    brush_mm: float  #: the brush in the gripper
    tip: tuple[float, float, float]  #: where the brush tip is (after a clean: over the towel)

    def to_dict(self) -> dict:
        return {"painted": self.painted, "pots": list(self.pots), "mixed": list(self.mixed),
                "brush_mm": self.brush_mm, "tip": list(self.tip)}

    @classmethod
    def from_dict(cls, d: dict) -> Start:
        tip = tuple(float(v) for v in d["tip"])
        return cls(int(d["painted"]), tuple(int(v) for v in d["pots"]), tuple(int(v) for v in d["mixed"]),
                   float(d["brush_mm"]), (tip[0], tip[1], tip[2]))


@dataclass
class Plan:
    steps: list[Step]
    units: list[Unit]
    servo: np.ndarray  # (S, 6) joint angles of every step (NaN rows for prompts)
    order: list[int]  # stroke indices in execution order
    colors: list[str]  # hex per palette index used by the plan
    shares: list[float]
    stats: dict[str, dict[int, int]] = field(default_factory=dict)  # dips/cleans/strokes per colour
    brushes: list[BrushTool] = field(default_factory=list)  #: the set, indexed by ``Unit.brush``
    prompts: dict[int, Prompt] = field(default_factory=dict)  #: unit index → what is asked there
    ml: dict[int, float] = field(default_factory=dict)  #: paint to mix per colour for the whole job
    start: Start | None = None  #: where it begins, when it continues an earlier plan

    def unit_of(self, step: int) -> Unit:
        return self.units[self.steps[step].unit]
