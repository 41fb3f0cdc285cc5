"""Exact export raster at any resolution (OpenCV, sub-pixel precise), from the shared geometry.

Each stroke is drawn as the swept disc along its sampled centre line: convex quads between the
samples, discs at the ends, and the wedges where the line turns, all with the stroke's colour.
Pieces of one stroke share a colour, so their overlapping anti-aliased edges leave no seams;
opacity makes the paint order the only thing that matters, as with a real brush.
"""

from __future__ import annotations

import cv2
import numpy as np

from brushbot.core.geometry import bezier_points
from brushbot.core.painting import Painting

#: Fixed-point bits for OpenCV's sub-pixel drawing.
SHIFT = 6
_ONE = 1 << SHIFT
#: OpenCV's anti-aliased fills spread ~0.65 px beyond the exact outline (measured on discs and
#: squares against their true areas); drawing that much inside makes the coverage exact.
AA_SPREAD_PX = 0.65


def samples_for(width_px: int, max_length: float) -> int:
    """Centre-line samples so the chord error stays below ~0.1 px at this resolution."""
    return int(np.clip(np.ceil(np.sqrt(max_length * width_px) * 1.2), 8, 96))


#: Turns of the centre line (radians, between consecutive samples) above which a joint is filled
#: with a full disc rather than the thin rectangle that covers gentle turns.
SHARP_TURN = 0.2

#: A stroke whose middle control point lies within this many pixels of its chord's middle is drawn
#: as its chord (the curve strays from the chord by at most half of it).
STRAIGHT_PX = 0.01

#: Below this width the raster is drawn supersampled without anti-aliasing and area-averaged
#: down: OpenCV's anti-aliased discs are a fraction of a pixel off at small radii.
SUPERSAMPLE_BELOW_PX = 1024


def supersampling(width_px: int) -> int:
    return 1 if width_px >= SUPERSAMPLE_BELOW_PX else min(8, -(-SUPERSAMPLE_BELOW_PX // width_px))


def draw_strokes(
    canvas: np.ndarray, ctrl: np.ndarray, rgb: np.ndarray, radius: float | np.ndarray, width_px: int,
) -> np.ndarray:
    """Draw strokes (canvas units) onto a uint8 RGB canvas in place and return it."""
    if len(ctrl) == 0:
        return canvas
    ss = supersampling(width_px)
    if ss > 1:
        h, w = canvas.shape[:2]
        big = cv2.resize(canvas, (w * ss, h * ss), interpolation=cv2.INTER_NEAREST)
        _draw(big, ctrl, rgb, radius, width_px * ss, cv2.LINE_8)
        canvas[...] = cv2.resize(big, (w, h), interpolation=cv2.INTER_AREA)
        return canvas
    return _draw(canvas, ctrl, rgb, radius, width_px, cv2.LINE_AA)


def _draw(
    canvas: np.ndarray, ctrl: np.ndarray, rgb: np.ndarray, radius: float | np.ndarray, width_px: int,
    line_type: int,
) -> np.ndarray:
    n_samples = samples_for(width_px, float(np.max(np.ptp(ctrl, axis=1))) + 1e-6)
    t = np.linspace(0.0, 1.0, n_samples + 1)
    # OpenCV pixel centres are at integer coordinates; ours at +0.5.
    pts = bezier_points(ctrl, t) * width_px - 0.5  # (N, T, 2)
    spread = AA_SPREAD_PX if line_type == cv2.LINE_AA else 0.0
    r = np.maximum(np.broadcast_to(np.asarray(radius, dtype=np.float64), (len(ctrl),)) * width_px - spread, 0.25)
    r_fixed = np.round(r * _ONE).astype(np.int64)
    colors = np.clip(np.asarray(rgb) * 255.0 + 0.5, 0, 255).astype(np.int32)
    fixed = np.round(pts * _ONE).astype(np.int64)
    d = np.diff(pts, axis=1)
    norm = np.linalg.norm(d, axis=-1, keepdims=True)
    unit = np.where(norm > 1e-9, d / np.maximum(norm, 1e-9), 0.0)
    nrm = np.stack([-unit[..., 1], unit[..., 0]], -1) * r[:, None, None]
    # Segment bodies: quads between consecutive samples, all built at once (N, S, 4, 2).
    quads = np.stack([pts[:, :-1] + nrm, pts[:, 1:] + nrm, pts[:, 1:] - nrm, pts[:, :-1] - nrm], axis=2)
    quads = np.round(quads * _ONE).astype(np.int32)
    # Joints: where the centre line turns, consecutive quads leave a thin wedge. Across a gentle
    # turn the rectangle spanned by the two quads' end edges fills it (the arc it misses is under
    # r·(1 − cos θ/2) ≈ 0.04 px at the turns our strokes make), for a sliver of the pixels a full
    # disc paints; sharp turns get the disc.
    turn = np.arccos(np.clip((unit[:, :-1] * unit[:, 1:]).sum(-1), -1.0, 1.0))  # (N, S-1)
    joint_rect = np.stack([pts[:, 1:-1] + nrm[:, :-1], pts[:, 1:-1] + nrm[:, 1:],
                           pts[:, 1:-1] - nrm[:, :-1], pts[:, 1:-1] - nrm[:, 1:]], axis=2)
    joint_rect = np.round(joint_rect * _ONE).astype(np.int32)
    sharp = turn > SHARP_TURN
    # A straight stroke's quads tile one rectangle: drawn as that, one call instead of one per
    # sample (the planners' strokes are mostly straight; a 1024-px render of the example's 3,325
    # strokes 0.61 → 0.17 s). Straight within a hundredth of a pixel counts: a strokes.json keeps
    # 0.1 µm, so a file's straight strokes bend by that much (rendering one 0.38 → 0.17 s).
    bow = np.abs(ctrl[:, 1] - (ctrl[:, 0] + ctrl[:, 2]) / 2.0).max(-1) * width_px  # middle off the chord (px)
    straight = (bow < STRAIGHT_PX) | ~(turn > 1e-6).any(1)
    body = np.stack([quads[:, 0, 0], quads[:, -1, 1], quads[:, -1, 2], quads[:, 0, 3]], axis=1)
    for i in range(len(ctrl)):
        color = tuple(int(c) for c in colors[i])
        rf = int(r_fixed[i])
        for j in (0, n_samples):  # round ends
            cv2.circle(canvas, (int(fixed[i, j, 0]), int(fixed[i, j, 1])), rf, color, -1, line_type, SHIFT)
        if straight[i]:
            cv2.fillConvexPoly(canvas, body[i], color, line_type, SHIFT)
            continue
        for j in range(n_samples):
            cv2.fillConvexPoly(canvas, quads[i, j], color, line_type, SHIFT)
        for j in np.flatnonzero(turn[i] > 1e-6):
            if sharp[i, j]:
                cv2.circle(canvas, (int(fixed[i, j + 1, 0]), int(fixed[i, j + 1, 1])), rf, color, -1,
                           line_type, SHIFT)
            else:
                cv2.fillConvexPoly(canvas, joint_rect[i, j], color, line_type, SHIFT)
    return canvas


def draw_ids(painting: Painting, width_px: int) -> np.ndarray:
    """``(H, W)`` int64: the index of the stroke that shows at each pixel (-1: bare paper), drawn
    without anti-aliasing (ids must not blend)."""
    h, w = painting.canvas.pixel_size(width_px)
    code = np.arange(1, len(painting) + 1)
    rgb = np.stack([code % 256, code // 256 % 256, code // 65536], -1) / 255.0
    canvas = np.zeros((h, w, 3), np.uint8)
    if len(painting):
        _draw(canvas, painting.ctrl, rgb, painting.widths / 2, width_px, cv2.LINE_8)
    c = canvas.astype(np.int64)
    return c[..., 0] + 256 * c[..., 1] + 65536 * c[..., 2] - 1


def blank_canvas(painting: Painting, width_px: int) -> np.ndarray:
    h, w = painting.canvas.pixel_size(width_px)
    bg = np.clip(np.asarray(painting.canvas.background) * 255 + 0.5, 0, 255).astype(np.uint8)
    return np.broadcast_to(bg, (h, w, 3)).copy()


def render_painting(painting: Painting, width_px: int, upto: int | None = None) -> np.ndarray:
    """The painting (first ``upto`` strokes) as uint8 RGB ``(H, W, 3)``."""
    n = len(painting) if upto is None else upto
    canvas = blank_canvas(painting, width_px)
    return draw_strokes(canvas, painting.ctrl[:n], painting.rgb[:n], painting.widths[:n] / 2, width_px)


def render_frames(painting: Painting, width_px: int, counts: list[int]) -> list[np.ndarray]:
    """Snapshots after each stroke count in ``counts`` (ascending), drawn incrementally."""
    canvas = blank_canvas(painting, width_px)
    frames, done = [], 0
    for c in counts:
        draw_strokes(canvas, painting.ctrl[done:c], painting.rgb[done:c], painting.widths[done:c] / 2, width_px)
        done = c
        frames.append(canvas.copy())
    return frames
