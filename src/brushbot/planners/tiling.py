"""Tiling over any planner: a pass on the whole canvas, then a grid of finer sub-canvases.

As in the paper (LearningToPaint's ``divide``), each tile is painted with the same brush *in tile
coordinates*, i.e. a brush D× finer on the canvas. Unlike LTP we keep the photo's aspect ratio,
enlarge the tiles so that neighbours overlap (strokes cross tile borders, so there is no seam to
blur), paint all tiles as one batch, and map every control point back to canvas coordinates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
import torch

from brushbot.core.brush import Brush
from brushbot.planners.base import Planner, Progress
from brushbot.render.export import draw_strokes


@dataclass(frozen=True)
class Tile:
    """A square sub-canvas: top-left corner and side, in canvas units."""

    x: float
    y: float
    side: float

    def to_canvas(self, ctrl: np.ndarray) -> np.ndarray:
        """Tile coordinates (tile width = 1) → canvas coordinates."""
        return ctrl * self.side + np.array([self.x, self.y])


def tile_grid(d: int, aspect: float, overlap: float = 0.125) -> list[Tile]:
    """``d`` tiles across the width, as many rows as keep them square, each enlarged by
    ``overlap`` of its side on every edge and kept inside the canvas."""
    if d < 1:
        raise ValueError("tiles must be at least 1")
    rows = max(1, round(d * aspect))
    pitch_x, pitch_y = 1.0 / d, aspect / rows
    side = min(max(pitch_x, pitch_y) * (1.0 + 2.0 * overlap), 1.0, aspect)
    tiles = []
    for r in range(rows):
        for c in range(d):
            cx, cy = (c + 0.5) * pitch_x, (r + 0.5) * pitch_y
            x = float(np.clip(cx - side / 2, 0.0, 1.0 - side))
            y = float(np.clip(cy - side / 2, 0.0, aspect - side))
            tiles.append(Tile(x, y, side))
    return tiles


def crop(image: np.ndarray, tile: Tile, px: int) -> np.ndarray:
    """Resample the tile's region of ``image`` (H, W, C; width = 1 canvas unit) to ``px × px``."""
    w = image.shape[1]
    scale = px / (tile.side * w)
    m = np.array([[scale, 0, -tile.x * w * scale], [0, scale, -tile.y * w * scale]], dtype=np.float64)
    interp = cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR
    if interp == cv2.INTER_AREA:  # warpAffine has no area filter: shrink first, then warp
        small = cv2.resize(image, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
        m = np.array([[1, 0, -tile.x * w * scale], [0, 1, -tile.y * w * scale]], dtype=np.float64)
        out = cv2.warpAffine(small, m, (px, px), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    else:
        out = cv2.warpAffine(image, m, (px, px), flags=interp, borderMode=cv2.BORDER_REPLICATE)
    return out.reshape(px, px, -1) if out.ndim == 2 else out


@dataclass
class Strokes:
    """Strokes in canvas units with their colours and brush widths, in paint order."""

    ctrl: np.ndarray  # (N, 3, 2)
    rgb: np.ndarray  # (N, 3)
    widths: np.ndarray  # (N,)
    whole: int = 0
    """How many of them the whole-canvas pass painted (the rest are tile strokes)."""
    tiles: int = 0
    """Tiles in the finer pass."""


def _region(image: np.ndarray, tile: Tile) -> np.ndarray:
    """The pixels of ``image`` (width = 1 canvas unit) under ``tile``."""
    w = image.shape[1]
    x0, y0 = int(tile.x * w), int(tile.y * w)
    side = max(1, int(math.ceil(tile.side * w)))
    return image[y0:y0 + side, x0:x0 + side]


def _to_tensor(img: np.ndarray) -> torch.Tensor:
    return torch.from_numpy(np.ascontiguousarray(img.transpose(2, 0, 1))).float()


def _mask_batch(masks: list[np.ndarray] | None) -> torch.Tensor | None:
    if masks is None:
        return None
    return torch.stack([torch.from_numpy(np.ascontiguousarray(m.reshape(1, *m.shape[:2]))).float() for m in masks])


def plan_tiled(
    planner: Planner, image: np.ndarray, brush: Brush, whole_strokes: int, tile_strokes: int,
    tiles: int, *, whole_px: int = 128, tile_px: int = 128, overlap: float = 0.125,
    mask: np.ndarray | None = None, progress: Progress | None = None, palette: np.ndarray | None = None,
    skip_tiles_below: float | None = None,
) -> Strokes:
    """Plan ``image`` (RGB float ``(H, W, 3)``) with a whole pass and a ``tiles``-wide grid.

    ``mask`` (an ``(H, W)`` content mask of the whole photo in [0, 1]) is resampled and cropped
    exactly like the photo for the whole pass and for every tile. ``palette`` ``(K, 3)``: the paints
    the whole pass is planned in (handed to the planner); the tiles are planned in continuous
    colour, their strokes given paints afterwards by what they show (``render/palette_fit.py``):
    on a 512-px paint (the two examples, BSDS 100075 and 100080; 10 paints) MSE 8–35 % lower
    than planning the tiles in the paints too, which keeps each fine stroke to the paint nearest
    the colour it was fitted to before later strokes covered any of it.
    ``skip_tiles_below``: tiles where the mask nowhere reaches this weight get no finer pass
    (outside a user's mask the paper is painted by the whole pass only: coarsely).
    """
    h, w = image.shape[:2]
    aspect = h / w
    grid = tile_grid(tiles, aspect, overlap) if tiles > 1 and tile_strokes > 0 else []
    if mask is not None:
        mask = cv2.resize(mask.astype(np.float32), (w, h), interpolation=cv2.INTER_AREA)
        if skip_tiles_below is not None:
            grid = [t for t in grid if _region(mask, t).max(initial=0.0) >= skip_tiles_below]
    total = whole_strokes + tile_strokes * len(grid)

    def tick(base: int, per: int) -> Progress:
        def f(i: int, n: int) -> None:
            if progress:
                progress(base + i * per, total)
        return f

    paints = {} if palette is None else {"palette": torch.as_tensor(np.asarray(palette), dtype=torch.float32)}
    parts_ctrl, parts_rgb, parts_w = [], [], []
    if whole_strokes > 0:
        wh = max(1, round(whole_px * aspect))
        target = cv2.resize(image, (whole_px, wh), interpolation=cv2.INTER_AREA)
        t = _to_tensor(target)[None]
        user = None if mask is None else [cv2.resize(mask, (whole_px, wh), interpolation=cv2.INTER_AREA)]
        plan = planner.plan(t, whole_strokes, brush, masks=_mask_batch(user),
                            progress=tick(0, 1), **paints)
        parts_ctrl.append(plan.ctrl[0].numpy().astype(np.float64))
        parts_rgb.append(plan.rgb[0].numpy().astype(np.float64))
        parts_w.append(np.full(len(parts_ctrl[-1]), brush.width))  # a policy may drop off-canvas strokes
    if grid:
        # The canvas so far, at the tiles' pixel density, is each tile's starting canvas.
        side = grid[0].side
        gw = int(math.ceil(tile_px / side))
        interp = cv2.INTER_AREA if gw < w else cv2.INTER_CUBIC
        src = np.clip(cv2.resize(image, (gw, max(1, round(gw * aspect))), interpolation=interp), 0, 1)
        canvas = np.full((src.shape[0], gw, 3), 255, np.uint8)
        if parts_ctrl:
            draw_strokes(canvas, parts_ctrl[0], parts_rgb[0], brush.radius, gw)
        canvas_f = canvas.astype(np.float32) / 255.0
        targets = torch.stack([_to_tensor(crop(src, t, tile_px)) for t in grid])
        starts = torch.stack([_to_tensor(crop(canvas_f, t, tile_px)) for t in grid])
        user = None
        if mask is not None:
            msrc = cv2.resize(mask, (gw, src.shape[0]), interpolation=interp)[..., None]
            user = [crop(msrc, t, tile_px) for t in grid]
        plan = planner.plan(targets, tile_strokes, brush, canvas=starts,
                            masks=_mask_batch(user),
                            progress=tick(whole_strokes, len(grid)))
        ctrl = plan.ctrl.numpy().astype(np.float64)  # (T, N, 3, 2) tile units
        glob = np.stack([t.to_canvas(ctrl[i]) for i, t in enumerate(grid)])
        # Interleave tiles stroke by stroke, so the painting sharpens everywhere at once.
        parts_ctrl.append(glob.transpose(1, 0, 2, 3).reshape(-1, 3, 2))
        parts_rgb.append(plan.rgb.numpy().astype(np.float64).transpose(1, 0, 2).reshape(-1, 3))
        parts_w.append(np.full(glob.shape[0] * glob.shape[1], brush.width * side))
    if not parts_ctrl:
        return Strokes(np.zeros((0, 3, 2)), np.zeros((0, 3)), np.zeros(0))
    whole = len(parts_ctrl[0]) if whole_strokes > 0 else 0
    return Strokes(np.concatenate(parts_ctrl), np.concatenate(parts_rgb), np.concatenate(parts_w), whole, len(grid))
