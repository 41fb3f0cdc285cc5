"""Interactive calibration as a key-driven state machine (the CLI only reads keys and prints).

The brush tip is jogged in the robot frame; each mark key stores the current tip position as a
paper corner, pot, water jar, towel or park position. Keeping this free of any terminal makes it
testable: a test feeds keys and checks the saved calibration.

A human takes seconds to minutes between keys, so the firmware's watchdog (which lifts the brush
and holds the arm when the host goes quiet) is switched off while calibrating and restored by
:meth:`Calibrator.finish`, which also parks the arm: calibration never leaves the brush in a pot.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from brushbot.robot import kinematics
from brushbot.robot.calibration import Calibration, Paper
from brushbot.robot.errors import DeviceError
from brushbot.robot.link import Link
from brushbot.robot.protocol import ERR_HELD

JOG = {"w": (1, 0, 0), "s": (-1, 0, 0), "a": (0, 1, 0), "d": (0, -1, 0), "r": (0, 0, 1), "f": (0, 0, -1)}
STEPS_MM = (0.1, 0.5, 1.0, 5.0, 20.0)
HELP = ("w/s ±x  a/d ±y  r/f up/down  [ ] step size  |  mark: t top-left  y top-right  b bottom-left  "
        "1–9 pot  W water  T towel  P park  |  x test pattern  q save+quit  Q quit")
SPEED = 20.0
#: The firmware's own watchdog time, restored when calibration ends.
DEFAULT_WATCHDOG_MS = 5000


class Calibrator:
    def __init__(self, cal: Calibration, link: Link) -> None:
        self.cal, self.link = cal, link
        self.tip = np.asarray(cal.park, dtype=np.float64)
        self.step_i = 3
        self.done = False
        self.save = False
        self.pattern = False  # set when the user asked for a test pattern (the CLI runs it)
        self._human_pace()
        self.goto(self.tip)

    def _human_pace(self) -> None:
        """Watchdog off (keys come at human pace) and any hold it already caused cleared."""
        for op, args in (("W", (0,)), ("R", ())):
            r = self.link.command(op, *args)
            if not r.ok:
                raise DeviceError(f"the arm refused {op}: {r.text}")

    @property
    def step(self) -> float:
        return STEPS_MM[self.step_i]

    def goto(self, target: np.ndarray) -> str:
        ik = kinematics.inverse(self.cal, target[None, :])
        if not ik.ok[0]:
            return f"unreachable: {np.round(target, 1).tolist()}"
        r = self.link.move(tuple(ik.servo[0]), SPEED, 2.0)
        if not r.ok and r.code == ERR_HELD:  # held anyway (a board that reset): clear it once
            self._human_pace()
            r = self.link.move(tuple(ik.servo[0]), SPEED, 2.0)
        if not r.ok:
            return f"the arm refused: {r.text}"
        self.tip = np.asarray(target, dtype=np.float64)
        return self.where()

    def finish(self) -> str:
        """Park (slowly, brush up first) and give the firmware its watchdog back."""
        up = self.tip + [0.0, 0.0, max(0.0, self.cal.park[2] - self.tip[2])]
        self.goto(up)
        msg = self.goto(np.asarray(self.cal.park, dtype=np.float64))
        self.link.command("W", DEFAULT_WATCHDOG_MS)
        return "parked" if msg.startswith("tip at") else msg

    def where(self) -> str:
        x, y, z = self.tip
        return f"tip at x={x:.1f} y={y:.1f} z={z:.1f} mm (step {self.step:g} mm)"

    def key(self, k: str) -> str:
        """Handle one key press; returns a line to show."""
        if k in JOG:
            return self.goto(self.tip + np.asarray(JOG[k], dtype=np.float64) * self.step)
        if k in "[]":
            self.step_i = max(0, min(len(STEPS_MM) - 1, self.step_i + (1 if k == "]" else -1)))
            return self.where()
        v = tuple(float(round(c, 2)) for c in self.tip)
        if k in ("t", "y", "b"):
            name = {"t": "tl", "y": "tr", "b": "bl"}[k]
            self.cal = replace(self.cal, paper=replace(self.cal.paper, **{name: v}))
            return f"marked paper corner {name} at {v}"
        if k.isdigit() and k != "0":
            i = int(k) - 1
            pots = list(self.cal.pots)
            while len(pots) <= i:
                pots.append(v)
            pots[i] = v
            self.cal = replace(self.cal, pots=pots)
            return f"marked pot {i + 1} at {v}"
        if k in ("W", "T", "P"):
            field = {"W": "water", "T": "towel", "P": "park"}[k]
            self.cal = replace(self.cal, **{field: v})
            return f"marked {field} at {v}"
        if k == "x":
            self.pattern = True
            return "test pattern: a square and its diagonals, 10 mm inside the sheet"
        if k in ("q", "Q"):
            self.done, self.save = True, k == "q"
            return "saving" if self.save else "quit without saving"
        return HELP


def pattern_strokes(paper: Paper) -> np.ndarray:
    """Straight strokes (N, 3, 2) in canvas mm for a canvas the size of the sheet."""
    w, h = paper.width_mm, paper.height_mm
    m = 10.0
    corners = [(m, m), (w - m, m), (w - m, h - m), (m, h - m)]
    lines = [(corners[i], corners[(i + 1) % 4]) for i in range(4)] + [(corners[0], corners[2]),
                                                                      (corners[1], corners[3])]
    out = []
    for a, b in lines:
        a, b = np.asarray(a), np.asarray(b)
        n = int(np.ceil(np.linalg.norm(b - a) / 90.0))  # strokes no longer than the brush limit
        for i in range(n):
            p, q = a + (b - a) * i / n, a + (b - a) * (i + 1) / n
            out.append([p, (p + q) / 2, q])
    return np.asarray(out, dtype=np.float64)
