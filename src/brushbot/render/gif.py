"""Animated GIF of the painting process: a frame every few strokes, the last frame held."""

from __future__ import annotations

from pathlib import Path

from PIL import Image

from brushbot.core.atomic import atomic_path
from brushbot.core.painting import Painting
from brushbot.render.export import render_frames


def frame_counts(n_strokes: int, frames: int = 100) -> list[int]:
    """Stroke counts after which a frame is taken: 0 (blank), ~evenly spaced, ending at n."""
    if n_strokes <= 0:
        return [0]
    every = max(1, -(-n_strokes // frames))
    counts = list(range(0, n_strokes, every))
    if counts[-1] != n_strokes:
        counts.append(n_strokes)
    return counts


def write_gif(painting: Painting, path: str | Path, width_px: int = 384, frames: int = 100,
              frame_ms: int = 60, hold_ms: int = 2000) -> int:
    """Write the GIF atomically; returns the number of frames."""
    counts = frame_counts(len(painting), frames)
    images = [Image.fromarray(f) for f in render_frames(painting, width_px, counts)]
    # One adaptive palette for the whole animation keeps colours steady between frames.
    pal = images[-1].quantize(colors=255, method=Image.Quantize.MEDIANCUT)
    quant = [im.quantize(palette=pal, dither=Image.Dither.NONE) for im in images]
    durations = [frame_ms] * (len(quant) - 1) + [hold_ms]
    with atomic_path(path, suffix=".gif") as tmp:
        quant[0].save(tmp, save_all=True, append_images=quant[1:], duration=durations, loop=0,
                      optimize=False, disposal=1)
    return len(quant)
