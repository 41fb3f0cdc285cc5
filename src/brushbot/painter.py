"""The paint job: photo → strokes plan, independent of any user interface.

Sizes the photo, chooses the k paints from it (what a person can actually mix), runs a planner
over the whole canvas in those paints and over its tiles, gives strokes planned in continuous
colour (the tiles') the paint nearest what they show, refits each paint's mix to the finished
plan, and returns a :class:`Painting` with the provenance the strokes.json format records.
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import cv2
import numpy as np

from brushbot import __version__
from brushbot.core.brush import Brush, Canvas
from brushbot.core.image_io import resize_to_width
from brushbot.core.options import SIZES, option
from brushbot.core.painting import Painting
from brushbot.core.palette import PaletteColor, nearest, photo_paints

if TYPE_CHECKING:  # the planners import torch: not needed to build the command line
    from brushbot.planners.base import Planner, Progress
    from brushbot.planners.passes import BrushPass
    from brushbot.planners.tiling import Strokes


@dataclass
class PaintOptions:
    strokes: int = option(200, "Strokes on the whole canvas.", flags=("-n",), min=0, metavar="N")
    tiles: int | None = option(None, "Tiles across the width for a finer second pass (1 = none).", flags=("-t",),
                               min=1, metavar="N", panel=SIZES,
                               shown="5 for greedy and policy (the paper's 125 + 25 x 125), 1 for search")
    """None: :func:`default_tiles`."""
    tile_strokes: int = option(125, "Strokes per tile.", min=0, metavar="N", panel=SIZES)
    colors: int = option(10, "Paints, chosen from the photo before planning; every stroke is planned in one of "
                             "them (0 = continuous colour).", flags=("-k",), min=0, max=64, metavar="K")
    size: int = option(512, "Working width of the photo in pixels.", min=32, max=4096, metavar="PX", panel=SIZES)
    width_mm: float = option(200.0, "Physical canvas width.", min=1.0, metavar="MM", panel=SIZES,
                             shown="200; with --arm the arm's sheet")
    seed: int = option(0, "Random seed (planner choices, palette).", metavar="N")
    brush: Brush = field(default_factory=Brush, metadata={"cli": False})
    passes: tuple[BrushPass, ...] = field(default=(), metadata={"cli": False})
    """Brush passes, coarse to fine (``planners/passes.py``), in place of ``strokes`` and the
    tiles: the widest brush on the whole canvas, finer ones where the content and faces are."""


def default_tiles(planner: Planner) -> int:
    """The paper's 125 + 25 × 125 for the bundle painters; none for the search planner, whose
    whole-canvas strokes already take seconds each batch."""
    return 1 if planner.name == "search" else 5


@dataclass
class PaintResult:
    painting: Painting
    target: np.ndarray  # the working image (RGB float)
    seconds: float


def paint_image(image: np.ndarray, planner: Planner, opts: PaintOptions, *,
                mask: np.ndarray | None = None, progress: Progress | None = None,
                meta: dict[str, Any] | None = None) -> PaintResult:
    """Plan a painting of an RGB float image.

    ``mask`` is the user's own content mask (any size, white = important); otherwise the VGG
    content mask is computed when the planner needs one.
    """
    from brushbot.planners.tiling import plan_tiled

    start = time.perf_counter()
    own_mask = mask is not None
    target = resize_to_width(image, opts.size)
    h, w = target.shape[:2]
    canvas = Canvas(width_mm=opts.width_mm, aspect=h / w)
    if opts.passes:
        strokes, brush, palette = _plan_in_passes(target, planner, opts, mask, progress)
        info = {"planner": planner.name, "seed": opts.seed, "brushbot": __version__, "px": [w, h],
                "strokes_whole": strokes.whole, "tiles": 0, "strokes_per_tile": 0,
                "passes": [{"width": p.width, "strokes": p.strokes} for p in opts.passes], **(meta or {})}
        return _finish(canvas, brush, strokes, info, palette, target, start)
    # The paints come first: a planner that can use them plans the whole pass in them (astronaut
    # 128², search, 10 paints: snapping a continuous plan afterwards 1.40x its MSE, planning in
    # them 1.14x); the tiles' fine strokes are planned in continuous colour and given paints by
    # what they show (planners/tiling.py). They are chosen while the network computes the mask.
    with ThreadPoolExecutor(max_workers=1) as pool:
        choosing = pool.submit(photo_paints, target, opts.colors, seed=opts.seed) if opts.colors > 0 else None
        if mask is None and planner.uses_mask:
            mask = photo_mask(target)
        palette = choosing.result() if choosing is not None else []
    paints = np.array([p.rgb for p in palette]) if palette else None
    # A user's mask weights the effort: tiles wholly outside its white part get no finer pass.
    skip = 0.05 if own_mask else None
    tiles = opts.tiles if opts.tiles is not None else default_tiles(planner)
    strokes = plan_tiled(planner, target, opts.brush, opts.strokes, opts.tile_strokes, tiles,
                         mask=mask, progress=progress, palette=paints, skip_tiles_below=skip)
    info = {"planner": planner.name, "seed": opts.seed, "brushbot": __version__, "px": [w, h],
            "strokes_whole": strokes.whole, "tiles": strokes.tiles,
            "strokes_per_tile": opts.tile_strokes if strokes.tiles else 0, **(meta or {})}
    return _finish(canvas, opts.brush, strokes, info, palette, target, start)


def _finish(canvas: Canvas, brush: Brush, strokes: Strokes, info: dict[str, Any], palette: list[PaletteColor],
            target: np.ndarray, start: float) -> PaintResult:
    """The painting of planned strokes: each given its paint, the paints refitted to the plan."""
    painting = Painting.from_arrays(canvas, brush, strokes.ctrl, strokes.rgb, widths=strokes.widths, meta=info)
    if palette and len(painting):
        from brushbot.render.palette_fit import refine_paints

        painting = painting.with_palette(palette, nearest(painting.rgb, palette))
        mapped_after = not np.allclose(painting.rgb, strokes.rgb, atol=1e-6)  # not planned in the paints
        painting = refine_paints(painting, target, reassign=mapped_after)
    return PaintResult(painting, target, time.perf_counter() - start)


def _plan_in_passes(target: np.ndarray, planner: Planner, opts: PaintOptions, mask: np.ndarray | None,
                    progress: Progress | None) -> tuple[Strokes, Brush, list[PaletteColor]]:
    """Brush passes: the focus (content mask and faces) places the finer brushes and weights the
    choice of paints, so a face gets its own skin tones."""
    from brushbot.planners.focus import face_boxes, face_map, focus_map
    from brushbot.planners.passes import plan_passes

    content = mask if mask is not None else photo_mask(target)
    content = cv2.resize(np.asarray(content, np.float32), (target.shape[1], target.shape[0]),
                         interpolation=cv2.INTER_AREA)
    focus = focus_map(content, face_map(target.shape[:2], face_boxes(target)))
    palette = photo_paints(target, opts.colors, seed=opts.seed, focus=focus) if opts.colors > 0 else []
    paints = np.array([p.rgb for p in palette]) if palette else None
    strokes, _ = plan_passes(planner, target, list(opts.passes), focus=focus,
                             mask=content if planner.uses_mask else None, palette=paints, progress=progress)
    widest = max(p.width for p in opts.passes)
    return strokes, Brush(width=widest, max_length=opts.brush.max_length), palette


def photo_mask(image: np.ndarray) -> np.ndarray:
    """The VGG content mask of the whole working photo, as the policies saw it in training; tiles
    take their crop of it (importance relative to the whole picture)."""
    from brushbot.perception.content_mask import content_mask

    return content_mask(image, image.shape[:2], precision="auto")
