"""From a photo to the sheet as printed: find the markers, undo the perspective, undo the light.

The homography comes from every corner of every marker found (at least three markers). The
colour correction is per pixel and per channel: the white of each tile's quiet zone and the black
of its border are measured in the rectified photo and fitted across the sheet as smooth surfaces
(quadratic with six or more tiles, else affine), so a lamp's falloff and its colour both go; the
paper then reads 1 and printed black :data:`~brushbot.robot.camera.markers.INK`.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from brushbot.core.errors import BrushbotError
from brushbot.robot.camera.markers import CELLS, DICTIONARY, INK, PLACES, MarkerLayout

#: Fewest markers that fix the sheet's position (each gives four corners).
MIN_MARKERS = 3


class SheetNotFound(BrushbotError):
    """The photo does not show enough of the markers around the sheet."""

    exit_code = 4


@dataclass(frozen=True)
class Rectified:
    """The sheet seen from straight above, lit evenly (float RGB, paper = 1)."""

    sheet: np.ndarray  #: (H, W, 3) the sheet only, at ``px_per_mm``
    px_per_mm: float
    found: tuple[int, ...]  #: ids of the markers found
    reproj_mm: float  #: RMS distance of the markers' corners from where the homography puts them


def find_markers(photo_bgr: np.ndarray) -> dict[int, np.ndarray]:
    """Marker id → its four corners in the photo (px)."""
    det = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(DICTIONARY), cv2.aruco.DetectorParameters())
    corners, ids, _ = det.detectMarkers(cv2.cvtColor(photo_bgr, cv2.COLOR_BGR2GRAY))
    if ids is None:
        return {}
    return {int(i): c.reshape(4, 2) for i, c in zip(ids.ravel(), corners, strict=True) if 0 <= i < len(PLACES)}


def rectify(photo_bgr: np.ndarray, width_mm: float, height_mm: float, layout: MarkerLayout = MarkerLayout(),
            px_per_mm: float = 2.0) -> Rectified:
    """The sheet of this size in the photo, rectified and colour-corrected."""
    found = find_markers(photo_bgr)
    if len(found) < MIN_MARKERS:
        names = ", ".join(PLACES[i] for i in sorted(found)) or "none"
        raise SheetNotFound(f"the camera sees {len(found)} of the {len(PLACES)} markers around the sheet "
                            f"({names}); at least {MIN_MARKERS} are needed: check the view and the light")
    ids = sorted(found)
    known = layout.corners(width_mm, height_mm)
    x0, y0, x1, y1 = layout.extent(width_mm, height_mm)
    img_pts = np.concatenate([found[i] for i in ids]).astype(np.float32)
    mm_pts = np.concatenate([known[i] for i in ids])
    px = ((mm_pts - [x0, y0]) * px_per_mm).astype(np.float32)
    hom, _ = cv2.findHomography(img_pts, px, 0)
    back = cv2.perspectiveTransform(img_pts[None], hom)[0]
    reproj = float(np.sqrt(((back - px) ** 2).sum(1).mean())) / px_per_mm
    size = (int(round((x1 - x0) * px_per_mm)), int(round((y1 - y0) * px_per_mm)))
    rgb = cv2.cvtColor(photo_bgr, cv2.COLOR_BGR2RGB).astype(np.float32)
    full = cv2.warpPerspective(rgb, hom, size, flags=cv2.INTER_LINEAR)
    white, black, where = _references(full, ids, layout, width_mm, height_mm, (x0, y0), px_per_mm)
    yy, xx = np.mgrid[0 : size[1], 0 : size[0]].astype(np.float64)
    mm = np.stack([xx / px_per_mm + x0, yy / px_per_mm + y0], -1)
    w_map, b_map = (_surface(where, v, mm, width_mm, height_mm) for v in (white, black))
    corrected = INK + (1.0 - INK) * (full - b_map) / np.maximum(w_map - b_map, 1.0)
    ox, oy = int(round(-x0 * px_per_mm)), int(round(-y0 * px_per_mm))
    sw, sh = int(round(width_mm * px_per_mm)), int(round(height_mm * px_per_mm))
    sheet = np.clip(corrected[oy : oy + sh, ox : ox + sw], 0.0, 1.0).astype(np.float32)
    return Rectified(sheet, px_per_mm, tuple(ids), reproj)


def _references(full: np.ndarray, ids: list[int], layout: MarkerLayout, width_mm: float, height_mm: float,
                origin: tuple[float, float], px_per_mm: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per found tile: median white of its quiet zone, median black of the marker's border ring,
    and the tile's centre (sheet mm)."""
    centres = layout.centres(width_mm, height_mm)
    h, cell = layout.marker_mm / 2, layout.marker_mm / CELLS
    whites, blacks = [], []
    for i in ids:
        cx, cy = (centres[i] - origin) * px_per_mm
        yy, xx = np.mgrid[0 : full.shape[0], 0 : full.shape[1]]
        d = np.maximum(np.abs(xx - cx), np.abs(yy - cy)) / px_per_mm  # square distance from centre, mm
        quiet = (d > h + 1.5) & (d < h + layout.quiet_mm - 1.5)
        border = (d > h - 0.75 * cell) & (d < h - 0.25 * cell)
        whites.append(np.median(full[quiet], axis=0))
        blacks.append(np.median(full[border], axis=0))
    return np.array(whites), np.array(blacks), centres[ids]


def _surface(where: np.ndarray, values: np.ndarray, mm: np.ndarray, width_mm: float, height_mm: float) -> np.ndarray:
    """Least-squares smooth surface through per-tile values (N, 3), evaluated at ``mm`` (H, W, 2)."""
    def basis(p: np.ndarray) -> np.ndarray:
        u, v = p[..., 0] / width_mm - 0.5, p[..., 1] / height_mm - 0.5
        terms = [np.ones_like(u), u, v] + ([u * u, u * v, v * v] if len(where) >= 6 else [])
        return np.stack(terms, -1)

    coef, *_ = np.linalg.lstsq(basis(where), values, rcond=None)
    return (basis(mm) @ coef).astype(np.float32)
