"""A webcam looking at the simulated sheet: perspective, a lamp's falloff and colour, blur, noise.

The scene is the table, the world's sheet (its painted image, paint multiplying the paper's
white) and the eight marker tiles taped around it (camera/markers.py). The camera sees it from
the front and above, so the sheet is a trapezoid; the light falls off towards the image's edges
and from one side, is warm, and the photo is blurred and noisy. Nothing here is known to the
host: it finds the sheet by the markers and corrects the colour from the tiles alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from brushbot.robot.camera.markers import INK, MarkerLayout, tile_image
from brushbot.robot.sim.world import World

#: Scene texture resolution (px per sheet mm) before the camera's projection.
SCENE_PX_PER_MM = 4.0


@dataclass(frozen=True)
class CameraModel:
    """How the simulated webcam and lamp see the sheet."""

    size: tuple[int, int] = (1280, 960)  #: photo width, height (px)
    #: Where the scene's extent corners (tl, tr, br, bl) land in the photo, as fractions of it:
    #: the far edge narrower (perspective) and a slight turn.
    quad: tuple[tuple[float, float], ...] = ((0.20, 0.08), (0.79, 0.11), (0.93, 0.93), (0.06, 0.90))
    paper_rgb: tuple[int, int, int] = (246, 243, 235)  #: the paper under this lamp, centre of view
    light_gain: tuple[float, float, float] = (1.0, 0.93, 0.80)  #: warm light (R, G, B)
    vignette: float = 0.30  #: brightness lost at the photo's corners
    side_falloff: float = 0.20  #: brightness lost across the photo from right to left
    blur_px: float = 1.2  #: Gaussian blur sigma (focus, motion)
    noise: float = 3.0  #: sensor noise sigma (0–255 levels)
    table_rgb: tuple[int, int, int] = (120, 105, 85)
    seed: int = 0


def scene(world: World, layout: MarkerLayout, model: CameraModel) -> tuple[np.ndarray, tuple[float, float]]:
    """The sheet with its tiles on the table (RGB, float reflectance × paper), and the sheet-mm
    coordinate of the texture's pixel (0, 0)."""
    s = SCENE_PX_PER_MM
    w_mm, h_mm = world.paper.width_mm, world.paper.height_mm
    x0, y0, x1, y1 = layout.extent(w_mm, h_mm)
    tex = np.empty((int(round((y1 - y0) * s)), int(round((x1 - x0) * s)), 3), np.float32)
    tex[:] = np.asarray(model.table_rgb, np.float32) / 255.0
    sheet = cv2.resize(world.image, (int(round(w_mm * s)), int(round(h_mm * s))), interpolation=cv2.INTER_LINEAR)
    ox, oy = int(round(-x0 * s)), int(round(-y0 * s))
    tex[oy : oy + sheet.shape[0], ox : ox + sheet.shape[1]] = sheet.astype(np.float32) / 255.0
    for mid, (cx, cy) in enumerate(layout.centres(w_mm, h_mm)):
        tile = tile_image(mid, layout, s).astype(np.float32) / 255.0
        tile = INK + (1.0 - INK) * tile  # printed black reflects a little
        tx, ty = int(round((cx - x0) * s - tile.shape[1] / 2)), int(round((cy - y0) * s - tile.shape[0] / 2))
        tex[ty : ty + tile.shape[0], tx : tx + tile.shape[1]] = tile[..., None]
    return tex * (np.asarray(model.paper_rgb, np.float32) / 255.0), (x0, y0)


def photograph(world: World, layout: MarkerLayout = MarkerLayout(), model: CameraModel = CameraModel(),
               shot: int = 0) -> np.ndarray:
    """One photo (BGR uint8, as cv2.VideoCapture gives) of the world's sheet; ``shot`` varies the noise."""
    tex, _ = scene(world, layout, model)
    w, h = model.size
    src = np.float32([[0, 0], [tex.shape[1], 0], [tex.shape[1], tex.shape[0]], [0, tex.shape[0]]])
    dst = np.float32([[fx * w, fy * h] for fx, fy in model.quad])
    table = np.asarray(model.table_rgb, np.float32) * np.asarray(model.paper_rgb, np.float32) / 255.0**2
    img = cv2.warpPerspective(tex, cv2.getPerspectiveTransform(src, dst), (w, h), flags=cv2.INTER_LINEAR,
                              borderValue=tuple(float(c) for c in table))
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    r2 = ((xx - w / 2) / (w / 2)) ** 2 / 2 + ((yy - h / 2) / (h / 2)) ** 2 / 2  # 1 at the corners
    light = (1.0 - model.vignette * r2) * (1.0 - model.side_falloff * (1.0 - xx / w))
    img = img * light[..., None] * np.asarray(model.light_gain, np.float32)
    img = cv2.GaussianBlur(img, (0, 0), model.blur_px)
    rng = np.random.default_rng((model.seed, shot))
    img = img * 255.0 + rng.normal(0.0, model.noise, img.shape).astype(np.float32)
    return cv2.cvtColor(np.clip(img + 0.5, 0, 255).astype(np.uint8), cv2.COLOR_RGB2BGR)

