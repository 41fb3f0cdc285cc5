"""Backlash compensation: a joint with play lags the command by half the play after it moves, in
the direction it moved, so the host overshoots by that much (as grbl's and Marlin's backlash
compensation do). Only the base and the wrist need it: the arm's weight keeps the shoulder and
the elbow on one side of their play, where the calibration's offsets absorb it.
"""

from __future__ import annotations

import numpy as np

from brushbot.robot.calibration import JOINTS, LIMITS, Calibration

#: Servo index of each joint that gets compensation.
PLAY_JOINTS = (0, 3)
#: Smaller changes than this (degrees) keep the previous direction.
STILL_DEG = 0.005
LO = np.array([lo for lo, _ in LIMITS])
HI = np.array([hi for _, hi in LIMITS])


class Compensator:
    """Turns planned servo angles into commanded ones, remembering each joint's last direction
    (unknown, so uncompensated, until the joint first moves)."""

    def __init__(self, cal: Calibration) -> None:
        self.half = np.zeros(6)
        for i in PLAY_JOINTS:
            self.half[i] = cal.joints[JOINTS[i]].backlash_deg
        self.prev: np.ndarray | None = None
        self.dir = np.zeros(6)

    def command(self, target: np.ndarray | tuple[float, ...]) -> tuple[float, ...]:
        t = np.asarray(target, dtype=np.float64)
        if not self.half.any():
            return tuple(float(v) for v in t)
        if self.prev is not None:
            d = t - self.prev
            self.dir = np.where(np.abs(d) > STILL_DEG, np.sign(d), self.dir)
        self.prev = t.copy()
        # Near a servo limit the overshoot is clipped: the firmware refuses a command past it.
        return tuple(float(v) for v in np.round(np.clip(t + self.half * self.dir, LO, HI), 2))
