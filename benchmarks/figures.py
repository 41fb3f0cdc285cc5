"""The README's pictures of the content mask, from the bundled examples.

    python benchmarks/figures.py            # writes docs/images/mask-*.png, first-strokes-*.png

- ``mask-<photo>.png``: what ``brushbot mask`` shows (photo, mask as a heat map, legend);
- ``first-strokes-<photo>.png``: the greedy planner's first 10 / 20 / 30 / 200 strokes with the
  plain l2 loss (top row) and the content-masked cm-l1 loss (bottom row), 128², one pass.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import torch

from brushbot.core.brush import Brush
from brushbot.core.image_io import load_image, save_png
from brushbot.evaluate.images import square_target
from brushbot.evaluate.replay import paint_in_place
from brushbot.perception.content_mask import content_mask, content_masks
from brushbot.perception.mask_view import mask_sheet
from brushbot.planners.registry import make_planner
from brushbot.render.raster import blank

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "images"
PHOTOS = ("astronaut.png", "grace_hopper.jpg")
AT = (10, 20, 30, 200)
SCALE = 2


def label(img: np.ndarray, text: str) -> np.ndarray:
    out = img.copy()
    cv2.putText(out, text, (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 2, cv2.LINE_AA)
    cv2.putText(out, text, (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
    return out


def first_strokes(photo: np.ndarray) -> np.ndarray:
    target = torch.from_numpy(square_target(photo, 128)).permute(2, 0, 1)[None].contiguous()
    masks = content_masks(target, "float32")
    rows = []
    for reward in ("l2", "cm-l1"):
        plan = make_planner("greedy", reward=reward).plan(target, max(AT), Brush(), masks=masks)
        canvas, done, cells = blank(1, 128, 128).contiguous(), 0, []
        for n in AT:
            paint_in_place(canvas, plan.ctrl[:, done:n].float(), plan.rgb[:, done:n].float(), Brush())
            done = n
            img = (canvas[0].clamp(0, 1).permute(1, 2, 0).numpy() * 255 + 0.5).astype(np.uint8)
            img = cv2.resize(img, None, fx=SCALE, fy=SCALE, interpolation=cv2.INTER_NEAREST)
            cells.append(label(img, f"{reward}, {n}"))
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
