"""Coarse to fine with a brush set: block in with the widest brush, then finer brushes only where
the content and the remaining error say.

A painter with a few brushes lays the masses with the big one over the whole sheet, then picks up
a smaller brush for the parts a viewer looks at. Each finer pass here paints *windows*: squares
of the canvas in which its brush is the planner's own 5 % brush (a 2.5 mm brush on a 200 mm sheet
paints windows 50 mm wide), placed one after another where the focus-weighted error of the
canvas so far is largest. A window's strokes are painted together (region by region, subject
first, as a painter works, not stroke by stroke over a grid), and the next window is chosen on
the canvas they leave. Any planner paints the windows, from the canvas under them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
import torch

from brushbot.core.brush import Brush
from brushbot.planners.base import Planner, Progress
from brushbot.planners.tiling import Strokes, Tile, crop
from brushbot.render.export import draw_strokes

#: The planners' own brush, as a share of the canvas it paints (the paper's 5 %).
PLANNER_BRUSH = Brush()


@dataclass(frozen=True)
class BrushPass:
    """``strokes`` strokes of a brush ``width`` canvas units wide (canvas width = 1)."""

    width: float
    strokes: int


@dataclass(frozen=True)
class WindowSettings:
    """How a finer pass places and paints its windows."""

    per_window: int = 30
    """Strokes painted in one window before the next is chosen."""
    batch: int = 4
    """Windows chosen at once (each on the error the previous ones in the batch left out) and
    planned as one batch: fewer planner calls for the same placements, nearly."""
    px: int = 128
    """Pixels across a window as its planner sees it (the planners' working size)."""
    map_px: int = 128
    """Pixels across the canvas of the error map the windows are placed on."""
    step: float = 0.25
    """Placement grid, in window sides."""


@dataclass(frozen=True)
class Window:
    """Where a finer pass painted, in canvas units, with the stroke range it holds."""

    tile: Tile
    first: int
    count: int
    width: float


def window_side(width: float, aspect: float) -> float:
    """The side of a window in which a brush ``width`` wide is the planners' brush, within the
    canvas (``aspect`` = height / width)."""
    return min(width / PLANNER_BRUSH.width, 1.0, aspect)


def _to_tensor(img: np.ndarray) -> torch.Tensor:
    return torch.from_numpy(np.ascontiguousarray(img.transpose(2, 0, 1))).float()


def place_windows(score: np.ndarray, side_px: int, count: int, step_px: int) -> list[tuple[int, int]]:
    """Top-left corners (pixels of ``score``) of ``count`` windows ``side_px`` wide, each where the
    sum of ``score`` under it is largest once the windows before it have taken their share (their
    pixels count no more)."""
    s = score.astype(np.float64).copy()
    h, w = s.shape
    side_px = max(1, min(side_px, h, w))
    ys = np.unique(np.r_[np.arange(0, h - side_px + 1, max(1, step_px)), h - side_px])
    xs = np.unique(np.r_[np.arange(0, w - side_px + 1, max(1, step_px)), w - side_px])
    corners = []
    for _ in range(count):
        sat = cv2.integral(s)
        sums = (sat[ys[:, None] + side_px, xs[None, :] + side_px] - sat[ys[:, None], xs[None, :] + side_px]
                - sat[ys[:, None] + side_px, xs[None, :]] + sat[ys[:, None], xs[None, :]])
        r, c = np.unravel_index(int(np.argmax(sums)), sums.shape)
        y, x = int(ys[r]), int(xs[c])
        corners.append((y, x))
        s[y:y + side_px, x:x + side_px] = 0.0
    return corners


def plan_passes(planner: Planner, image: np.ndarray, passes: list[BrushPass], *, focus: np.ndarray,
                mask: np.ndarray | None = None, palette: np.ndarray | None = None,
                progress: Progress | None = None, settings: WindowSettings | None = None,
                whole_px: int = 128) -> tuple[Strokes, list[Window]]:
    """Plan ``image`` (RGB float ``(H, W, 3)``, width = 1 canvas unit) in brush ``passes``, widest
    first. The first pass paints the whole canvas (in ``palette`` when given); each later pass
    paints windows where ``focus`` (``(H, W)``, how much a pixel's error matters) times the squared
    error of the canvas so far is largest, in continuous colour (the caller gives them paints).
    ``mask``: the content mask the planner weights by, cropped like the photo."""
    cfg = settings or WindowSettings()
    h, w = image.shape[:2]
    aspect = h / w
    passes = sorted((p for p in passes if p.strokes > 0), key=lambda p: -p.width)
    total = sum(p.strokes for p in passes)
    if not passes:
        return Strokes(np.zeros((0, 3, 2)), np.zeros((0, 3)), np.zeros(0)), []
    finest = min(window_side(p.width, aspect) for p in passes)
    gw = max(whole_px, int(math.ceil(cfg.px / finest)))
    gh = max(1, round(gw * aspect))
    interp = cv2.INTER_AREA if gw < w else cv2.INTER_CUBIC
    src = np.clip(cv2.resize(image, (gw, gh), interpolation=interp), 0, 1).astype(np.float32)
    mask_src = None if mask is None else cv2.resize(mask.astype(np.float32), (gw, gh), interpolation=interp)[..., None]
    mh = max(1, round(cfg.map_px * aspect))
    focus_map = cv2.resize(focus.astype(np.float32), (cfg.map_px, mh), interpolation=cv2.INTER_AREA)
    target_map = cv2.resize(src, (cfg.map_px, mh), interpolation=cv2.INTER_AREA)
    canvas = np.full((gh, gw, 3), 255, np.uint8)
    ctrl_parts, rgb_parts, width_parts = [], [], []
    windows: list[Window] = []
    done = 0

    def add(ctrl: np.ndarray, rgb: np.ndarray, width: float) -> None:
        nonlocal done
        ctrl_parts.append(ctrl)
        rgb_parts.append(rgb)
        width_parts.append(np.full(len(ctrl), width))
        draw_strokes(canvas, ctrl, rgb, width / 2, gw)
        done += len(ctrl)

    first, rest = passes[0], passes[1:]
    whole = 0
    if first.width / PLANNER_BRUSH.width >= min(1.0, aspect):  # the planners' brush or wider: whole canvas
        wh = max(1, round(whole_px * aspect))
        target = _to_tensor(cv2.resize(image, (whole_px, wh), interpolation=cv2.INTER_AREA).astype(np.float32))[None]
        m = None if mask is None else torch.from_numpy(
            cv2.resize(mask.astype(np.float32), (whole_px, wh), interpolation=cv2.INTER_AREA))[None, None]
        paints = {} if palette is None else {"palette": torch.as_tensor(np.asarray(palette), dtype=torch.float32)}
        plan = planner.plan(target, first.strokes, Brush(width=first.width, max_length=PLANNER_BRUSH.max_length),
                            masks=m, progress=None if progress is None else (lambda i, _n: progress(i, total)),
                            **paints)
        add(plan.ctrl[0].numpy().astype(np.float64), plan.rgb[0].numpy().astype(np.float64), first.width)
        whole = done
    else:
        rest = passes  # a brush too narrow for the whole canvas paints windows from the start

    def paint(tiles: list[Tile], counts: list[int], width: float) -> None:
        """Plan ``tiles`` as one batch from the canvas under them; their strokes go in window by window."""
        base, n = done, len(tiles)
        starts = torch.stack([_to_tensor(crop(canvas.astype(np.float32) / 255.0, t, cfg.px)) for t in tiles])
        targets = torch.stack([_to_tensor(crop(src, t, cfg.px)) for t in tiles])
        masks = None if mask_src is None else torch.stack([_to_tensor(crop(mask_src, t, cfg.px)) for t in tiles])
        tick = None if progress is None else (lambda i, _n: progress(base + i * n, total))
        plan = planner.plan(targets, max(counts), PLANNER_BRUSH, canvas=starts, masks=masks, progress=tick)
        ctrl, rgb = plan.ctrl.numpy().astype(np.float64), plan.rgb.numpy().astype(np.float64)
        for t, c, colours, k in zip(tiles, ctrl, rgb, counts, strict=True):
            windows.append(Window(t, done, k, width))
            add(t.to_canvas(c[:k]), colours[:k], width)

    for p in rest:
        side = window_side(p.width, aspect)
        side_map = max(1, round(side * cfg.map_px))
        left = p.strokes
        while left > 0:
            now = cv2.resize(canvas, (cfg.map_px, mh), interpolation=cv2.INTER_AREA).astype(np.float32) / 255.0
            score = focus_map * ((now - target_map) ** 2).sum(-1)
            n = min(cfg.batch, math.ceil(left / cfg.per_window))
            corners = place_windows(score, side_map, n, max(1, round(cfg.step * side_map)))
            tiles = [Tile(min(x / cfg.map_px, 1.0 - side), min(y / cfg.map_px, aspect - side), side)
                     for y, x in corners]
            counts = [min(cfg.per_window, left - i * cfg.per_window) for i in range(n)]
            paint(tiles, counts, p.width)
            left -= sum(counts)
    strokes = Strokes(np.concatenate(ctrl_parts), np.concatenate(rgb_parts), np.concatenate(width_parts), whole)
    if progress is not None:
        progress(total, total)
    return strokes, windows
