"""On ``sim://`` nobody can see the brush: say where the simulated tip really is against the
nearest mark of the sheet, the way a user's eyes would during `robot calibrate`."""

from __future__ import annotations

import numpy as np

from brushbot.robot.calibration_run import MARK_NAMES
from brushbot.robot.sim.world import World


def tip_against_marks(world: World) -> str:
    """One line: the real tip's offset from the nearest sheet mark and its height above the paper."""
    tip = world.last_tip
    if not np.isfinite(tip).all():
        return "sim: the tip has not moved yet"
    p = world.paper
    uv = world.sheet.to_canvas(tip[None])[0]
    height = float(world.sheet.height_above(tip[None])[0] - world.sheet.surface(uv[None])[0])
    marks = {name: np.array([fu * p.width_mm, fv * p.height_mm]) for (fu, fv), name in MARK_NAMES.items()}
    name, at = min(marks.items(), key=lambda kv: float(np.linalg.norm(uv - kv[1])))
    du, dv = uv - at
    where = (f"{abs(du):.1f} mm {'right' if du >= 0 else 'left'}, {abs(dv):.1f} mm {'down' if dv >= 0 else 'up'} "
             f"the sheet of the {name}")
    return f"sim: tip {abs(height):.1f} mm {'above' if height >= 0 else 'into'} the paper, {where}"
