"""The paints that bring a planned painting closest to the photo, in closed form.

With opaque paint the rendered picture is linear in the paint colours once the strokes are fixed:
each pixel shows the paper times the part no stroke covers plus, for every paint ``k``, its colour
times ``V_k`` — how much of the pixel the strokes in that paint cover where nothing later covers
them. The paints minimising the squared error are then a ``K × K`` least-squares solve. Each
stroke keeps its paint; only the mix of each paint is corrected. ``V`` comes from the export
raster with one-hot "colours" on small canvases, where anti-aliased edges are a large part of the
picture, and from a map of which stroke shows at each pixel on large ones (one drawing instead
of four; measured on the example's default 512-px paint: MSE 0.005409 against 0.005382, 0.4 s
against 2.7 s; at 128 px the map made the fit worse than none, 1.166x against 1.156x the
continuous plan, the anti-aliased fit 1.144x).
"""

from __future__ import annotations

import numpy as np

from brushbot.core.painting import Painting, PaletteColor
from brushbot.core.palette import to_lab
from brushbot.render.export import draw_ids, draw_strokes

#: From this working width on, visibility is read from the map of which stroke shows where.
MAP_FROM_PX = 256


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


def refine_paints(painting: Painting, target: np.ndarray, reassign: bool = False) -> Painting:
    """The painting with each paint's mix refitted to ``target`` (RGB float, the working photo),
    unused paints dropped and shares = the part of the paint laid that each one is.

    ``reassign`` first gives each stroke the paint nearest the photo where the stroke stays
    visible — for a plan whose colours were mapped to the paints after planning (the policy
    planner), whose strokes' colours were fitted partly to pixels later strokes cover. Measured
    on the example's default paint: MSE 0.00607 → 0.00544 (0.00541 with the refit). Strokes
    covered entirely keep their paint.
    """
    if not painting.palette or not len(painting):
        return painting
    h, w = target.shape[:2]
    y = target.reshape(-1, 3).astype(np.float64)
    owner = draw_ids(painting, w).reshape(-1) if reassign or w >= MAP_FROM_PX else None
    if reassign:
        painting = _reassign(painting, owner, y)
    old = np.array([p.rgb for p in painting.palette])
    used = np.bincount(painting.color, minlength=len(old)) > 0
    if owner is not None and w >= MAP_FROM_PX:
        colours = _fit_from_map(painting.color, owner, y, old)
    else:
        colours = _fit_from_visibility(visibility(painting, w), y, old, painting.canvas.background, used)
    area = np.bincount(painting.color, weights=stroke_area(painting), minlength=len(old))
    keep = np.flatnonzero(used)[np.argsort(-area[used], kind="stable")]  # most used first
    remap = np.full(len(old), -1, dtype=np.int64)
    remap[keep] = np.arange(len(keep))
    share = area[keep] / max(area[keep].sum(), 1e-12)
    lab = to_lab(colours[keep])
    palette = [PaletteColor(tuple(float(c) for c in colours[i]), float(s), tuple(float(c) for c in lab[j]))
               for j, (i, s) in enumerate(zip(keep, share, strict=True))]
    return painting.with_palette(palette, remap[painting.color])


def _fit_from_visibility(v: np.ndarray, y: np.ndarray, old: np.ndarray, background: tuple[float, float, float],
                         used: np.ndarray) -> np.ndarray:
    """The least-squares paints ``(K, 3)`` for visibility ``v`` ``(H·W, K)`` and photo ``y``
    ``(H·W, 3)``: a ``K × K`` solve."""
    paper = 1.0 - v.sum(1, keepdims=True)
    y = y - paper * np.asarray(background, dtype=np.float64)
    fit = used & (v.sum(0) > 1e-6)  # a paint entirely painted over has no say in the picture
    colours = old.copy()
    if fit.any():
        vf = v[:, fit]
        rest = v[:, ~fit] @ old[~fit] if (~fit).any() else 0.0
        gram = vf.T @ vf + 1e-9 * np.eye(int(fit.sum()))
        colours[fit] = np.clip(np.linalg.solve(gram, vf.T @ (y - rest)), 0.0, 1.0)
    return colours


def _fit_from_map(color: np.ndarray, owner: np.ndarray, y: np.ndarray, old: np.ndarray) -> np.ndarray:
    """The least-squares paints for a map of which stroke shows at each pixel: each pixel shows
    one paint wholly, so the solve's matrix is diagonal and each paint is the mean photo colour
    where it shows (the dense solve on a 512-px paint: the same paints to 1e-13, measured 5x the
    time). A paint shown nowhere keeps its colour."""
    shown = owner >= 0
    paint = color[owner[shown]]
    counts = np.bincount(paint, minlength=len(old))
    sums = np.stack([np.bincount(paint, weights=y[shown, c], minlength=len(old)) for c in range(3)], -1)
    colours = old.copy()
    seen = counts > 0
    colours[seen] = np.clip(sums[seen] / counts[seen, None], 0.0, 1.0)
    return colours


def _reassign(painting: Painting, owner: np.ndarray, y: np.ndarray) -> Painting:
    shown = owner >= 0
    ids, yy = owner[shown], y[shown]
    counts = np.bincount(ids, minlength=len(painting))
    sums = np.stack([np.bincount(ids, weights=yy[:, c], minlength=len(painting)) for c in range(3)], -1)
    seen = counts > 0
    paints = np.array([p.rgb for p in painting.palette])
    color = painting.color.copy()
    mean = sums[seen] / counts[seen, None]
    color[seen] = ((mean[:, None, :] - paints[None]) ** 2).sum(-1).argmin(1)
    return painting.with_palette(painting.palette, color)
