"""Where the four ArUco markers sit around the sheet, and the page to print them from.

The markers lie *outside* the sheet, one beyond each corner and each edge's middle, so a canvas
as large as the sheet never paints over them. Each is printed on a white tile whose quiet zone is
the white reference and whose black border the black reference for colour correction
(camera/rectify.py); eight of them around the sheet let that correction follow a lamp's falloff
across it, not just its colour.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

DICTIONARY = cv2.aruco.DICT_4X4_50
#: Where each marker id goes, clockwise from the top-left corner (sheet frame, y down).
PLACES = ("top-left", "top", "top-right", "right", "bottom-right", "bottom", "bottom-left", "left")
#: Each place as (x, y) in sheet widths/heights, and the direction the tile sits outside it.
_AT = ((0, 0, -1, -1), (0.5, 0, 0, -1), (1, 0, 1, -1), (1, 0.5, 1, 0),
       (1, 1, 1, 1), (0.5, 1, 0, 1), (0, 1, -1, 1), (0, 0.5, -1, 0))
#: Reflectance of printed black relative to the paper (a typical laser or inkjet black).
INK = 0.06
#: Cells across a 4×4 marker with its one-cell black border.
CELLS = 6


@dataclass(frozen=True)
class MarkerLayout:
    """Sizes of the printed marker tiles (mm)."""

    marker_mm: float = 24.0  #: black square's side
    quiet_mm: float = 6.0  #: white margin around it on the tile
    gap_mm: float = 2.0  #: between the tile and the sheet's corner

    @property
    def tile_mm(self) -> float:
        return self.marker_mm + 2 * self.quiet_mm

    def centres(self, width_mm: float, height_mm: float) -> np.ndarray:
        """(8, 2) marker centres in sheet mm, just outside the sheet (order of :data:`PLACES`)."""
        o = self.tile_mm / 2 + self.gap_mm
        return np.array([[fx * width_mm + dx * o, fy * height_mm + dy * o] for fx, fy, dx, dy in _AT])

    def corners(self, width_mm: float, height_mm: float) -> np.ndarray:
        """(8, 4, 2) each marker's corners in sheet mm, in ArUco's order (tl, tr, br, bl)."""
        h = self.marker_mm / 2
        square = np.array([[-h, -h], [h, -h], [h, h], [-h, h]])
        return self.centres(width_mm, height_mm)[:, None, :] + square[None]

    def extent(self, width_mm: float, height_mm: float) -> tuple[float, float, float, float]:
        """(x0, y0, x1, y1) in sheet mm of the sheet with its tiles."""
        m = self.tile_mm + self.gap_mm
        return -m, -m, width_mm + m, height_mm + m


def marker_image(marker_id: int, side_px: int) -> np.ndarray:
    """The marker's black-and-white square (uint8, ``side_px`` square)."""
    d = cv2.aruco.getPredefinedDictionary(DICTIONARY)
    return cv2.aruco.generateImageMarker(d, marker_id, side_px)


def tile_image(marker_id: int, layout: MarkerLayout, px_per_mm: float) -> np.ndarray:
    """A marker on its white tile (uint8 grey), ``tile_mm`` square at ``px_per_mm``."""
    side = int(round(layout.tile_mm * px_per_mm))
    m = int(round(layout.marker_mm * px_per_mm))
    tile = np.full((side, side), 255, np.uint8)
    o = (side - m) // 2
    tile[o : o + m, o : o + m] = marker_image(marker_id, m)
    return tile


def printable_page(layout: MarkerLayout, px_per_mm: float, page_mm: tuple[float, float] = (210.0, 297.0)) -> np.ndarray:
    """A page (RGB) with the eight tiles, each labelled with its place and framed for cutting."""
    w, h = (int(round(v * px_per_mm)) for v in page_mm)
    page = np.full((h, w, 3), 255, np.uint8)
    tile_px = int(round(layout.tile_mm * px_per_mm))
    step = int(round((layout.tile_mm + 28.0) * px_per_mm))
    x0, y0 = int(20 * px_per_mm), int(25 * px_per_mm)
    font = max(0.4, px_per_mm / 8)
    for mid, name in enumerate(PLACES):
        x, y = x0 + (mid % 2) * step * 2, y0 + (mid // 2) * step
        page[y : y + tile_px, x : x + tile_px] = tile_image(mid, layout, px_per_mm)[..., None]
        cv2.rectangle(page, (x - 1, y - 1), (x + tile_px, y + tile_px), (160, 160, 160), 1)
        cv2.putText(page, f"{mid}: {name}", (x, y + tile_px + int(6 * px_per_mm)), cv2.FONT_HERSHEY_SIMPLEX,
                    font, (0, 0, 0), max(1, int(px_per_mm / 6)), cv2.LINE_AA)
    note = (f"print at 100 %: each black square {layout.marker_mm:g} mm; tape each tile {layout.gap_mm:g} mm "
            "outside its place on the sheet")
    cv2.putText(page, note, (x0, int(15 * px_per_mm)), cv2.FONT_HERSHEY_SIMPLEX, font * 0.55, (0, 0, 0),
                max(1, int(px_per_mm / 8)), cv2.LINE_AA)
    return page
