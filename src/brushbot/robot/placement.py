"""Where the canvas lies in the robot frame: the sheet's measured corners define a slanted plane."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from brushbot.core.brush import Canvas
from brushbot.robot.calibration import Calibration
from brushbot.robot.errors import UnreachableError

#: A canvas may overhang the measured sheet by this much (measurement slack).
FIT_TOLERANCE_MM = 1.0


@dataclass(frozen=True)
class Placement:
    """Affine map from canvas millimetres (x right, y down) to brush-tip touch points."""

    origin: np.ndarray  # canvas (0, 0) in the robot frame
    ex: np.ndarray  # robot-frame step per canvas mm along x
    ey: np.ndarray  # robot-frame step per canvas mm along y
    #: Measured sheet heights ``(K, 3)``: canvas x, y (mm) and height above the corners' plane.
    bumps: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    @property
    def normal(self) -> np.ndarray:
        n = np.cross(self.ex, self.ey)
        n = n / np.linalg.norm(n)
        return -n if n[2] < 0 else n

    def surface(self, xy_mm: np.ndarray) -> np.ndarray:
        """Height of the sheet above the corners' plane at canvas points: inverse-distance
        weighting of the measured heights (exact at each touched point)."""
        xy = np.asarray(xy_mm, dtype=np.float64)
        if not len(self.bumps):
            return np.zeros(xy.shape[:-1])
        d2 = ((xy[..., None, :] - self.bumps[:, :2]) ** 2).sum(-1)
        w = 1.0 / (d2 + 1e-6)
        return (w * self.bumps[:, 2]).sum(-1) / w.sum(-1)

    def to_robot(self, xy_mm: np.ndarray) -> np.ndarray:
        xy = np.asarray(xy_mm, dtype=np.float64)
        flat = self.origin + xy[..., 0:1] * self.ex + xy[..., 1:2] * self.ey
        return flat + self.surface(xy)[..., None] * self.normal if len(self.bumps) else flat

    def to_canvas(self, p: np.ndarray) -> np.ndarray:
        """Inverse map, projecting a robot point onto the sheet plane (for the simulator)."""
        m = np.stack([self.ex, self.ey], axis=1)  # (3, 2)
        d = np.asarray(p, dtype=np.float64) - self.origin
        sol, *_ = np.linalg.lstsq(m, d.reshape(-1, 3).T, rcond=None)
        return sol.T.reshape(np.shape(p)[:-1] + (2,))

    def height_above(self, p: np.ndarray) -> np.ndarray:
        """Signed height of robot points above the sheet plane, along its normal."""
        return (np.asarray(p, dtype=np.float64) - self.origin) @ self.normal


def place(cal: Calibration, canvas: Canvas) -> Placement:
    """Centre the canvas on the calibrated sheet; refuse a canvas larger than the sheet."""
    tl, tr, bl = (np.asarray(v, dtype=np.float64) for v in (cal.paper.tl, cal.paper.tr, cal.paper.bl))
    w, h = cal.paper.width_mm, cal.paper.height_mm
    if canvas.width_mm > w + FIT_TOLERANCE_MM or canvas.height_mm > h + FIT_TOLERANCE_MM:
        raise UnreachableError(
            f"the canvas ({canvas.width_mm:.0f} × {canvas.height_mm:.0f} mm) is larger than the "
            f"calibrated sheet ({w:.0f} × {h:.0f} mm)"
        )
    ux = (tr - tl) / w
    uy = bl - tl
    uy = uy - ux * (uy @ ux)  # orthogonalise: measured corners are never exactly square
    uy = uy / np.linalg.norm(uy)
    shift = np.array([(w - canvas.width_mm) / 2, (h - canvas.height_mm) / 2, 0.0])
    origin = tl + ux * shift[0] + uy * shift[1]
    bumps = np.asarray(cal.paper.height_map, dtype=np.float64).reshape(-1, 3) - shift
    return Placement(origin=origin, ex=ux, ey=uy, bumps=bumps)
