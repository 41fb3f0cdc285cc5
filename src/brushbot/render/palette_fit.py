"""The paints that bring a planned painting closest to the photo, in closed form.

With opaque paint the rendered picture is linear in the paint colours once the strokes are fixed:
each pixel shows the paper times the part no stroke covers plus, for every paint ``k``, its colour
times ``V_k`` — how much of the pixel the strokes in that paint cover where nothing later covers
them. ``V`` is drawn exactly by the export raster (painting with one-hot "colours"), and the
paints minimising the squared error are a ``K × K`` least-squares solve. Each stroke keeps its
paint; only the mix of each paint is corrected.
"""

from __future__ import annotations

import numpy as np

from brushbot.core.painting import Painting, PaletteColor
from brushbot.core.palette import to_lab
from brushbot.render.export import draw_strokes


def visibility(painting: Painting, width_px: int) -> np.ndarray:
    """``(H·W, K)``: the part of each pixel that shows each paint in the finished painting."""
    k = len(painting.palette)
    h, w = painting.canvas.pixel_size(width_px)
    parts = []
    for first in range(0, k, 3):  # three paints per pass, one per channel
        one_hot = np.zeros((len(painting), 3))
        for ch in range(3):
            one_hot[painting.color == first + ch, ch] = 1.0
        canvas = np.zeros((h, w, 3), np.uint8)
        draw_strokes(canvas, painting.ctrl, one_hot, painting.widths / 2, width_px)
        parts.append(canvas.reshape(-1, 3).astype(np.float64) / 255.0)
    return np.concatenate(parts, axis=1)[:, :k]


def stroke_area(painting: Painting) -> np.ndarray:
    """Paint laid by each stroke, in canvas units² (covered later or not, it was used)."""
    return painting.widths * (painting.lengths() + painting.widths)


def fit_paints(painting: Painting, target: np.ndarray) -> Painting:
    """The painting with each paint's colour refitted to ``target`` (RGB float, the working
    photo), unused paints dropped and shares = the part of the paint laid that each one is."""
    if not painting.palette or not len(painting):
        return painting
    h, w = target.shape[:2]
    v = visibility(painting, w)
    paper = 1.0 - v.sum(1, keepdims=True)
    bg = np.asarray(painting.canvas.background, dtype=np.float64)
    y = target.reshape(-1, 3).astype(np.float64) - paper * bg
    old = np.array([p.rgb for p in painting.palette])
    used = np.bincount(painting.color, minlength=len(old)) > 0
    seen = v.sum(0) > 1e-6  # a paint entirely painted over has no say in the picture
    fit = used & seen
    colours = old.copy()
    if fit.any():
        vf = v[:, fit]
        rest = v[:, ~fit] @ old[~fit] if (~fit).any() else 0.0
        gram = vf.T @ vf + 1e-9 * np.eye(int(fit.sum()))
        colours[fit] = np.clip(np.linalg.solve(gram, vf.T @ (y - rest)), 0.0, 1.0)
    area = np.bincount(painting.color, weights=stroke_area(painting), minlength=len(old))
    keep = np.flatnonzero(used)[np.argsort(-area[used], kind="stable")]  # most used first
    remap = np.full(len(old), -1, dtype=np.int64)
    remap[keep] = np.arange(len(keep))
    share = area[keep] / max(area[keep].sum(), 1e-12)
    lab = to_lab(colours[keep])
    palette = [PaletteColor(tuple(float(c) for c in colours[i]), float(s), tuple(float(c) for c in lab[j]))
               for j, (i, s) in enumerate(zip(keep, share, strict=True))]
    return painting.with_palette(palette, remap[painting.color])
