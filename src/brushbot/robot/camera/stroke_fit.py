"""What the stroke-test photo says about the brush: width against press depth, and how far one
dip goes before the mark thins and skips.

Widths are read across each stroke, column by column, where the rectified sheet is darker than
halfway between paper and paint (half-maximum, so blur does not widen the mark). The long run,
painted from one dip, gives the width and coverage against the distance painted since the dip;
the press widths (read a few centimetres after their dip) are scaled back to a full brush with
the thinning measured there. Width against press is the measured points made monotone and
interpolated linearly: nothing about the brush's shape is assumed.

Each width is paired with the depth the tip really reached (the test sheet's ``reached``), not
the one commanded: the tip wanders ±0.2 mm on servo ticks, and the edge of a mark is drawn by its
widest footprints, so a column is as wide as the deepest press within half a mark of it.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from brushbot.core.atomic import write_text
from brushbot.robot.stroke_test import PRESS_X, ROW_MM, RUN_X, TestSheet

#: Read the press strokes over this stretch (mm after the stroke's start), past the touch-down.
WINDOW_MM = (10.0, 40.0)
#: Coverage under which the brush counts as run out.
RUN_OUT_COVERAGE = 0.9
BIN_MM = 10.0
#: Rounds of refining the presses the widths were painted at (each from the curve of the last).
PRESS_ROUNDS = 3


@dataclass(frozen=True)
class StrokeModel:
    """The measured brush: what compiling needs to choose a press and when to dip."""

    press_mm: tuple[float, ...]
    width_mm: tuple[float, ...]  #: with a full brush, at each press depth
    thin_per_mm: float  #: share of the width lost per mm painted since the dip
    run_out_mm: float  #: painted length after a dip at which coverage falls under 0.9
    #: how much deeper than commanded the widest footprints went, on average over the press strokes
    deeper_mm: float

    def width_at(self, press_mm: float | np.ndarray) -> np.ndarray:
        """Width painted where the tip reaches this depth (mm below the sheet), with a full brush."""
        return np.interp(press_mm, self.press_mm, self.width_mm)

    def press_for(self, width_mm: float) -> float:
        """Press depth to command for this width with a full brush (clamped to the tested range):
        the depth that paints it, less how much deeper than commanded the arm reaches."""
        return float(np.interp(width_mm, self.width_mm, self.press_mm)) - self.deeper_mm

    def save(self, path: str | Path) -> None:
        write_text(path, json.dumps(asdict(self), indent=1) + "\n")

    @classmethod
    def load(cls, path: str | Path) -> StrokeModel:
        d = json.loads(Path(path).read_text("utf-8"))
        return cls(tuple(d["press_mm"]), tuple(d["width_mm"]), float(d["thin_per_mm"]), float(d["run_out_mm"]),
                   float(d["deeper_mm"]))


def _dark(sheet: np.ndarray) -> np.ndarray:
    return 1.0 - sheet.mean(-1)  # 0 on paper, towards 1 in paint


def _band(dark: np.ndarray, y_mm: float, x_mm: tuple[float, float], ppm: float) -> np.ndarray:
    y0, y1 = int(round((y_mm - ROW_MM / 2) * ppm)), int(round((y_mm + ROW_MM / 2) * ppm))
    return dark[y0:y1, int(round(x_mm[0] * ppm)) : int(round(x_mm[1] * ppm))]


def _widths(band: np.ndarray, ppm: float, level: float) -> np.ndarray:
    """Width (mm) of the mark in each column of a band, at half of the paint's darkness ``level``."""
    return (band > level / 2).sum(0) / ppm


def _line(x: np.ndarray, xp: np.ndarray, fp: np.ndarray) -> np.ndarray:
    """Linear interpolation, continued straight past both ends (the tip also goes shallower and
    deeper than the shallowest and deepest strokes' presses)."""
    y = np.interp(x, xp, fp)
    lo, hi = (fp[1] - fp[0]) / (xp[1] - xp[0]), (fp[-1] - fp[-2]) / (xp[-1] - xp[-2])
    return np.where(x < xp[0], fp[0] + (x - xp[0]) * lo, np.where(x > xp[-1], fp[-1] + (x - xp[-1]) * hi, y))


def pressed(reached: np.ndarray, x_mm: tuple[float, float], width: tuple[np.ndarray, np.ndarray],
            ppm: float) -> float:
    """The press a stroke's measured width belongs to. A column of the mark is as wide as the widest
    chord of the footprints around it (each as wide as ``width``, the curve so far, says for the
    depth the tip reached there); the press whose footprint alone is that wide, median over the
    read-out's columns."""
    press, wide = width
    cols = np.arange(int(round(x_mm[0] * ppm)), int(round(x_mm[1] * ppm))) / ppm + 0.5 / ppm
    x, radius = reached[:, 0], np.clip(_line(reached[:, 2], press, wide), 0.0, None) / 2
    span = 2 * np.sqrt(np.clip(radius[None, :] ** 2 - (x[None, :] - cols[:, None]) ** 2, 0.0, None)).max(1)
    return float(np.median(_line(span, wide, press)))


def fit(sheet: np.ndarray, ppm: float, test: TestSheet) -> StrokeModel:
    """The brush from a rectified, colour-corrected photo of the test sheet (float RGB, paper 1)."""
    dark = _dark(sheet)
    run = [_band(dark, y, RUN_X, ppm) for y in test.run_y]
    level = float(np.percentile(run[0][:, : int(BIN_MM * 5 * ppm)], 99))  # the paint, fresh from the dip
    # the long run: width and coverage in bins of distance since the dip
    dist, width, cover = [], [], []
    n_bin = int(round(BIN_MM * ppm))
    for j, band in enumerate(run):
        for b in range(band.shape[1] // n_bin):
            cols = band[:, b * n_bin : (b + 1) * n_bin]
            w = float(np.median(_widths(cols, ppm, level)))
            core = cols[cols.shape[0] // 2 - 2 : cols.shape[0] // 2 + 3]  # the stroke's middle rows
            dist.append(j * (RUN_X[1] - RUN_X[0]) + (b + 0.5) * BIN_MM)
            width.append(w)
            cover.append(float(np.clip(core / level, 0.0, 1.0).mean()))  # blur keeps the mean
    dist_a, width_a, cover_a = np.array(dist), np.array(width), np.array(cover)
    out = np.nonzero(cover_a < RUN_OUT_COVERAGE)[0]
    run_out = float(dist_a[out[0]] - BIN_MM / 2) if len(out) else float(dist_a[-1] + BIN_MM / 2)
    full = dist_a < min(run_out, dist_a[-1]) * 0.8  # before skipping sets in
    slope, w0 = np.polyfit(dist_a[full], width_a[full], 1) if full.sum() >= 3 else (0.0, width_a[0])
    thin = max(0.0, float(-slope / w0))
    # press strokes, read a few cm after their dip and scaled back to a full brush
    at = (WINDOW_MM[0] + WINDOW_MM[1]) / 2
    x = (PRESS_X[0] + WINDOW_MM[0], PRESS_X[0] + WINDOW_MM[1])
    painted = [float(np.median(_widths(_band(dark, y, x, ppm), ppm, level))) for y in test.rows_y]
    widths = np.asarray(painted) / (1.0 - thin * at)
    press = np.array([float(np.median(r[:, 2])) for r in test.reached])
    for _ in range(PRESS_ROUNDS):  # the curve and the presses it was painted at, refined together
        order = np.argsort(press)
        mono = np.maximum.accumulate(widths[order])
        curve = (press[order], mono + np.arange(len(mono)) * 1e-6)  # strictly rising, for inverting
        press = np.array([pressed(r, x, curve, ppm) for r in test.reached])
    order = np.argsort(press)
    mono = np.maximum.accumulate(widths[order])
    return StrokeModel(tuple(float(v) for v in press[order]), tuple(float(v) for v in mono), thin, run_out,
                       float(np.mean(press - np.asarray(test.depths))))
