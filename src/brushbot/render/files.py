"""The files of a painting, written in one step: strokes.json, painting.png and, when asked, the
stroke sequence as a GIF and the layers as an SVG; with the MSE of the picture as saved."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from brushbot.core import strokes_file
from brushbot.core.atomic import write_text
from brushbot.core.image_io import save_png
from brushbot.core.options import SIZES, option
from brushbot.core.painting import Painting
from brushbot.render.export import render_painting


@dataclass(frozen=True)
class FileOptions:
    """Which files beside strokes.json, and how wide the picture."""

    png_width: int = option(1024, "Width of painting.png.", min=16, max=8192, metavar="PX", panel=SIZES)
    gif: bool = option(False, "Also write painting.gif (the stroke sequence).")
    svg: bool = option(False, "Also write painting.svg (layers in paint order).")


@dataclass(frozen=True)
class Written:
    files: list[str]
    """Their names in the folder, in the order written."""
    mse: float
    """Plain MSE of painting.png against the working image (:func:`rendered_mse`)."""


def write_painting(painting: Painting, target: np.ndarray, folder: Path, opts: FileOptions) -> Written:
    """Write the painting's files into ``folder`` (created), each atomically."""
    from brushbot.render.gif import write_gif
    from brushbot.render.svg import to_svg

    folder.mkdir(parents=True, exist_ok=True)
    strokes_file.save(painting, folder / "strokes.json")
    picture = render_painting(painting, opts.png_width)
    save_png(folder / "painting.png", picture)
    files = ["strokes.json", "painting.png"]
    if opts.gif:
        write_gif(painting, folder / "painting.gif")
        files.append("painting.gif")
    if opts.svg:
        write_text(folder / "painting.svg", to_svg(painting))
        files.append("painting.svg")
    return Written(files, rendered_mse(painting, target, picture))


def rendered_mse(painting: Painting, target: np.ndarray, picture: np.ndarray) -> float:
    """Plain MSE of the painting as rendered against the working image ``target``: ``picture``
    (the saved render) area-averaged to the working size when it is at least that wide, else
    the painting rendered afresh at that size."""
    h, w = target.shape[:2]
    if picture.shape[1] >= w:
        final = cv2.resize(picture, (w, h), interpolation=cv2.INTER_AREA).astype(np.float32) / 255.0
    else:
        final = render_painting(painting, w).astype(np.float32) / 255.0
    return float(np.mean((final - target) ** 2))
