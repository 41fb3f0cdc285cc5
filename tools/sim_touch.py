"""The simulated human at calibration: jogs the brush tip onto a mark until it just touches.

The human sees where the real tip is (the world's, with the arm's errors) and where the mark is,
and jogs by what they see in steps of at least 0.1 mm: over the mark first, then down onto it,
until it is within their eye's precision. For the tests and benchmarks (the product never calls it).
"""

from __future__ import annotations

import numpy as np

from brushbot.robot.calibration_run import EDGE_MIDDLES, MARKS, Calibrator
from brushbot.robot.sim.world import World

HOVER_MM = 5.0


def touch_mark(c: Calibrator, world: World, uv: tuple[float, float], eye_mm: float = 0.2,
               tries: int = 40) -> tuple[float, ...]:
    """Jog onto the sheet mark ``uv`` (sheet mm); returns the servo angles it touched at."""
    mark = world.sheet.to_robot(np.asarray(uv, dtype=np.float64))
    up = world.sheet.normal
    for target in (mark + HOVER_MM * up, mark):
        for _ in range(tries):
            err = target - world.last_tip
            if np.linalg.norm(err) <= eye_mm:
                break
            jog = np.round(err, 1)
            msg = c.goto(c.tip + jog)
            if not msg.startswith("tip at"):
                raise RuntimeError(f"cannot touch mark {uv}: {msg}")
        else:
            raise RuntimeError(f"the simulated human could not reach mark {uv}")
    return tuple(float(a) for a in c.link.status().angles)


def touch_session(c: Calibrator, world: World, keys: str, bad: int | None = None,
                  off_mm: tuple[float, float] = (10.0, 0.0)) -> str:
    """A whole calibration by the simulated human: each key of ``keys`` touches that mark (``F``
    fits); the touch number ``bad`` lands ``off_mm`` beside its mark. A mark out of the arm's
    reach is skipped, as a user skips it. Returns what the last fit said ("" without one)."""
    w, h = c.sheet_mm
    n, said = 0, ""
    for k in keys:
        if k == "F":
            said = c.key("F")
            continue
        frac = MARKS[k] if k != "e" else EDGE_MIDDLES[c.edge_i % 4]
        dx, dy = off_mm if n == bad else (0.0, 0.0)
        try:
            touch_mark(c, world, (frac[0] * w + dx, frac[1] * h + dy))
        except RuntimeError:
            c.edge_i += k == "e"
            continue
        c.key(k)
        n += 1
    return said
