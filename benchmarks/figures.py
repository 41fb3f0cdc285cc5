"""The README's pictures of the content mask, from the bundled examples.

    python benchmarks/figures.py            # writes docs/images/mask-*.png, first-strokes-*.png

- ``mask-<photo>.png``: what ``brushbot mask`` shows (photo, mask as a heat map, legend);
- ``first-strokes-<photo>.png``: the first 10 / 30 / 100 / 200 strokes of the default 512-px paint
  (`brushbot paint photo`, 10 paints), without the greedy planner's blocking-in phase (top row)
  and as shipped (bottom row).
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import torch

from brushbot.core.image_io import load_image, save_png
from brushbot.perception.content_mask import content_mask
from brushbot.perception.mask_view import mask_sheet
from brushbot.planners.registry import make_planner

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "images"
PHOTOS = ("astronaut.png", "grace_hopper.jpg")
AT = (10, 30, 100, 200)
CELL = 256


def label(img: np.ndarray, text: str) -> np.ndarray:
    out = img.copy()
    cv2.putText(out, text, (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 2, cv2.LINE_AA)
    cv2.putText(out, text, (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
    return out


def first_strokes(photo: np.ndarray) -> np.ndarray:
    from dataclasses import replace

    from brushbot.painter import PaintOptions, paint_image
    from brushbot.planners.greedy.block_in import BlockIn
    from brushbot.render.export import draw_strokes

    rows = []
    base = make_planner("greedy")
    for name, planner in (("without blocking-in", replace(base, blocking=BlockIn(strokes=0))), ("default", base)):
        p = paint_image(photo, planner, PaintOptions()).painting
        h = round(CELL * p.canvas.aspect)
        cells = []
        for n in AT:
            canvas = np.full((h, CELL, 3), 255, np.uint8)
            draw_strokes(canvas, p.ctrl[:n], p.rgb[:n], np.asarray(p.widths)[:n] / 2, CELL)
            cells.append(label(canvas, f"{name}, {n}"))
        rows.append(np.concatenate(cells, axis=1))
    return np.concatenate(rows, axis=0)


def main() -> None:
    torch.manual_seed(0)
    for name in PHOTOS:
        photo = load_image(ROOT / "examples" / name)
        stem = Path(name).stem.replace("_", "-")
        h, w = photo.shape[:2]
        width = 256
        save_png(OUT / f"mask-{stem}.png", mask_sheet(photo, content_mask(photo, (round(h * width / w), width))))
        save_png(OUT / f"first-strokes-{stem}.png", first_strokes(photo))
        print(f"wrote docs/images/mask-{stem}.png, first-strokes-{stem}.png")


if __name__ == "__main__":
    main()
