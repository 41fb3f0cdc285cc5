"""Animated GIF of the painting process: a frame every few strokes, the last frame held.

People watch the blocking-in: the first strokes change the picture most, so they get about half
the frames (a tiled plan's 3,000 fine strokes would otherwise take ~93 of 99 frames). The paper
is always in the GIF's colour table, exactly: a palette fitted to the finished painting alone
has no white and tinted the bare paper (231, 226, 217).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from brushbot.core.atomic import atomic_path
from brushbot.core.painting import Painting
from brushbot.render.export import render_frames

#: Strokes that get about half the frames (the whole-canvas pass of a default plan).
EARLY_STROKES = 200


def frame_counts(n_strokes: int, frames: int = 100, early: int = EARLY_STROKES) -> list[int]:
    """Stroke counts after which a frame is taken: 0 (blank), ..., n; the first ``early`` strokes
    get half the frames when they are under half the strokes, otherwise the spacing is even."""
    if n_strokes <= 0:
        return [0]
    frames = max(1, frames)
    if 2 * early >= n_strokes or frames < 4:
        counts = np.linspace(0, n_strokes, frames + 1)
    else:
        half = frames // 2
        counts = np.concatenate([np.linspace(0, early, half + 1), np.linspace(early, n_strokes, frames - half + 1)[1:]])
    return sorted({int(round(c)) for c in counts})


#: The GIF colour table entry that holds the paper colour.
PAPER_INDEX = 255


def _gif_palette(last: Image.Image, paper: tuple[int, int, int]) -> Image.Image:
    """255 colours fitted to the finished painting plus the exact paper colour."""
    fitted = last.quantize(colors=255, method=Image.Quantize.MEDIANCUT)
    entries = (fitted.getpalette() or [])[: 255 * 3]
    entries = entries + [0] * (255 * 3 - len(entries)) + list(paper)
    pal = Image.new("P", (1, 1))
    pal.putpalette(entries)
    return pal


def write_gif(painting: Painting, path: str | Path, width_px: int = 384, frames: int = 100,
              frame_ms: int = 60, hold_ms: int = 2000) -> int:
    """Write the GIF atomically; returns the number of frames."""
    counts = frame_counts(len(painting), frames)
    arrays = render_frames(painting, width_px, counts)
    paper = tuple(int(v) for v in np.clip(np.asarray(painting.canvas.background) * 255 + 0.5, 0, 255))
    # One palette for the whole animation keeps colours steady between frames.
    pal = _gif_palette(Image.fromarray(arrays[-1]), paper)  # type: ignore[arg-type]
    quant = []
    for a in arrays:
        q = Image.fromarray(a).quantize(palette=pal, dither=Image.Dither.NONE)
        # Pillow maps to the palette at reduced precision (white came out 252): bare paper is
        # set to the paper's own entry.
        idx = np.asarray(q).copy()
        idx[(a == np.array(paper, np.uint8)).all(-1)] = PAPER_INDEX
        out = Image.frombytes("P", q.size, idx.tobytes())
        out.putpalette(pal.getpalette())
        quant.append(out)
    durations = [frame_ms] * (len(quant) - 1) + [hold_ms]
    with atomic_path(path, suffix=".gif") as tmp:
        quant[0].save(tmp, save_all=True, append_images=quant[1:], duration=durations, loop=0,
                      optimize=False, disposal=1)
    return len(quant)
