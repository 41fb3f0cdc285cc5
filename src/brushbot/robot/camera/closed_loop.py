"""Painting in passes that look at the paper: plan a share of the stroke budget, paint it, photograph
the sheet, and plan the next share from the photographed canvas (the planners' start canvas), so
what the arm missed — paint that skipped, strokes that landed off — is painted over by the strokes
still to come. One pass is open loop: the whole budget planned from a white canvas.

The planner is any :class:`brushbot.planners.base.Planner`, used through ``plan`` only; the arm and
the camera come in as ``paint_and_look`` (paint this painting, return the canvas as photographed).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import torch

from brushbot.core.brush import Brush, Canvas
from brushbot.core.painting import Painting, PaletteColor
from brushbot.core.palette import nearest

if TYPE_CHECKING:
    from brushbot.planners.base import Planner

#: Paint this painting on the sheet and return the canvas as photographed (float RGB, H×W×3 at
#: any size; it is resized to the planning size).
PaintAndLook = Callable[[Painting], np.ndarray]


@dataclass(frozen=True)
class LoopOptions:
    strokes: int = 200  #: the whole budget
    passes: int = 4  #: photos and replans (1: open loop)
    width_mm: float = 200.0
    brush: Brush = field(default_factory=Brush)


@dataclass
class LoopResult:
    paintings: list[Painting]  #: one per pass, in the order painted
    photos: list[np.ndarray]  #: the canvas as photographed after each pass (planning size)


def _tensor(img: np.ndarray) -> torch.Tensor:
    return torch.from_numpy(np.ascontiguousarray(img.transpose(2, 0, 1), dtype=np.float32))[None]


def _resize(img: np.ndarray, w: int, h: int) -> np.ndarray:
    import cv2

    return cv2.resize(img.astype(np.float32), (w, h), interpolation=cv2.INTER_AREA)


def paint_in_passes(target: np.ndarray, planner: Planner, palette: list[PaletteColor], opts: LoopOptions,
                    paint_and_look: PaintAndLook) -> LoopResult:
    """Paint ``target`` (float RGB at the planning size) in ``opts.passes`` planned-then-seen passes."""
    h, w = target.shape[:2]
    canvas = np.ones_like(target, dtype=np.float32)
    paints = torch.tensor(np.array([p.rgb for p in palette]), dtype=torch.float32)
    shares = np.diff(np.round(np.linspace(0, opts.strokes, opts.passes + 1)).astype(int))
    result = LoopResult([], [])
    for n in shares:
        plan = planner.plan(_tensor(target), int(n), opts.brush, canvas=_tensor(canvas), palette=paints)
        ctrl, rgb = plan.ctrl[0].numpy().astype(np.float64), plan.rgb[0].numpy().astype(np.float64)
        painting = Painting.from_arrays(Canvas(opts.width_mm, h / w), opts.brush, ctrl, rgb)
        painting = painting.with_palette(palette, nearest(painting.rgb, palette))
        canvas = _resize(paint_and_look(painting), w, h)
        result.paintings.append(painting)
        result.photos.append(canvas)
    return result
