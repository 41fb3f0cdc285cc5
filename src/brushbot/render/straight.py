"""Coverage of straight strokes, read only where they can colour: scan lines across each.

A stroke whose middle control point is halfway between its ends is a straight capsule, and its
coverage is the renderer's (``render/raster.py``: ``clamp(r + ½ − distance, 0, 1)`` at pixel
centres) without sampling a polyline or measuring a square patch: along the stroke's main axis
(x, or y for a steep one) every pixel column of its extent, and in each the short run of pixels
within reach of it. The fine round scores several nearby strokes of each pick this way
(``planners/greedy/exact.py``), and the strokes it chooses are then painted from the coverage it measured
(:func:`paint_pixels`). (Measuring a bundle's coverage this way only to composite it measured
slower than the patch renderer for the policy's bundles of 5–20 short strokes: 0.7–0.9 ms
against 0.55–0.65; it pays when the coverage is already there.)
"""

from __future__ import annotations

import numpy as np
import torch

from brushbot.render.cache import cached_tensors


@cached_tensors(maxsize=32)
def _centres(n: int, dtype: torch.dtype, device: str) -> torch.Tensor:
    """``(n,)``: 0.5, 1.5, …: pixel centres from a pixel boundary."""
    return torch.arange(n, dtype=dtype, device=device) + 0.5


def scan_pixels(start: torch.Tensor, end: torch.Tensor, radius_px: float, height: int,
                width: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """The pixels any of a pick's strokes ``start``–``end`` ``(B, k, m, 2)`` (pixels) can colour,
    as the same number ``n`` per pick: flat canvas indices ``(B, k, n)`` and pixel-centre x, y
    ``(B, k, 1, n)``. Pixels off the canvas (and a pick's spare ones, when another needs more)
    are placed far away, where no stroke covers them, and read as pixel 0.

    They are scan lines across the pick's mean stroke: along its main axis (x, or y for a steep
    one) every pixel column from the first variant's end to the last, and in each the run of
    pixels within the coverage radius plus the farthest any variant's end lies from the mean
    stroke's line (no point of a segment lies farther from a line than both its ends) — each
    pixel once, and no search over a square patch."""
    b, k = start.shape[:2]
    reach = np.float32(radius_px + 0.5)  # coverage is 0 from r + ½ on
    # each pick's scan geometry in numpy: a few dozen operations on a few numbers per pick, each a
    # fraction of a torch operation's fixed cost (a painting's time goes to their count)
    s, e = (t.detach().cpu().numpy().reshape(b * k, -1, 2) for t in (start, end))
    ref = s.mean(1)  # (K, 2): the mean stroke's start
    d = e.mean(1) - ref
    ends = np.concatenate([s, e], 1) - ref[:, None]  # (K, 2m, 2) from the mean stroke's start
    off = np.abs(ends[..., 0] * d[:, 1:] - ends[..., 1] * d[:, :1]).max(1)
    band = off / np.maximum(np.hypot(d[:, 0], d[:, 1]), np.float32(1e-3)) + reach  # distance from the line
    steep = np.abs(d[:, 1]) > np.abs(d[:, 0])  # scan along y
    du, dv = np.where(steep, d[:, 1], d[:, 0]), np.where(steep, d[:, 0], d[:, 1])
    au, av = np.where(steep, ref[:, 1], ref[:, 0]), np.where(steep, ref[:, 0], ref[:, 1])
    along = np.where(steep[:, None], ends[..., 1], ends[..., 0]) + au[:, None]  # (K, 2m): main axis
    u0 = np.floor(along.min(1) - reach)  # the first column's boundary
    slope = dv / np.where(du == 0, np.float32(1.0), du)
    half = band * np.sqrt(slope * slope + np.float32(1.0))  # the band's half height across the main axis
    cols = int((along.max(1) + reach - u0).max()) + 1
    rows = int(half.max() * 2) + 2
    u = u0[:, None] + (np.arange(cols, dtype=np.float32) + np.float32(0.5))  # (K, cols): column centres
    v = np.floor(av[:, None] + slope[:, None] * (u - au[:, None]) - half[:, None])  # each column's first row
    u, v, steep = (torch.from_numpy(x).to(start.device) for x in (u, v, steep))
    v = v[..., None] + _centres(rows, start.dtype, str(start.device))  # (K, cols, rows)
    u = u[..., None].expand_as(v)
    steep = steep.view(-1, 1, 1)
    px = torch.where(steep, v, u).view(b, k, -1)  # (B, k, n)
    py = torch.where(steep, u, v).view(b, k, -1)
    on = (px > 0) & (px < width) & (py > 0) & (py < height)
    flat = (py.long() * width).add_(px.long()).masked_fill_(~on, 0)
    off = ~on[:, :, None]
    return flat, px[:, :, None].masked_fill(off, -1e4), py[:, :, None].masked_fill(off, -1e4)


def capsule_coverage(px: torch.Tensor, py: torch.Tensor, start: torch.Tensor, end: torch.Tensor,
                     radius_px: float) -> torch.Tensor:
    """The renderer's coverage α of ``m`` capsules ``start``–``end`` ``(B, k, m, 2)`` at pixel
    centres ``px``, ``py`` ``(B, k, 1, n)``, with its square, as one block ``(B, k, 2m, n)``: α²,
    then α (what one matrix product of sums over the pixels wants). Each pixel's coordinates
    along and across every stroke come from one matrix product, then the distance to the stroke
    from the across part and what lies past an end. (The renderer's ``sqrt(d² + 1e-6)`` differs
    by under 1e-6 px where it matters, at the edge.)"""
    m = start.shape[2]
    # each stroke's axes from its ends in numpy (a few numbers a stroke: see scan_pixels)
    s, e = (t.detach().cpu().numpy() for t in (start, end))
    mid, chord = (s + e) * np.float32(0.5), e - s
    length = np.sqrt((chord * chord).sum(-1, keepdims=True))  # (B, k, m, 1)
    dot = length < 1e-6  # a dab: any direction measures the distance to its point
    unit = np.where(dot, np.array([1.0, 0.0], np.float32), chord / np.maximum(length, np.float32(1e-6)))
    ux, uy, cx, cy = unit[..., 0], unit[..., 1], mid[..., 0], mid[..., 1]  # (B, k, m)
    rows = np.concatenate([np.stack([ux, uy, -(cx * ux + cy * uy)], -1),  # along, then across
                           np.stack([-uy, ux, cx * uy - cy * ux], -1)], 2)  # (B, k, 2m, 3)
    rows, half = (torch.from_numpy(x).to(px.device) for x in (rows, length * np.float32(0.5)))
    pix = torch.cat([px, py, torch.ones_like(px)], 2)  # (B, k, 3, n)
    st = rows @ pix  # (B, k, 2m, n): along, then across
    past = st[:, :, :m].abs_().sub_(half).clamp_(min=0.0)
    cover = st[:, :, m:]
    cover.square_().addcmul_(past, past).sqrt_().neg_().add_(radius_px + 0.5).clamp_(0.0, 1.0)
    torch.mul(cover, cover, out=st[:, :, :m])  # the along block, no longer needed, takes α²
    return st


def is_straight(ctrl: torch.Tensor, tol: float = 1e-6) -> bool:
    """Whether every quadratic Bézier of ``ctrl`` ``(…, 3, 2)`` (any units) has its middle point
    halfway between its ends, within ``tol``: then it is its chord."""
    return bool(((ctrl[..., 1, :] - (ctrl[..., 0, :] + ctrl[..., 2, :]) / 2.0).abs() <= tol).all())


def paint_pixels(canvas: torch.Tensor, pixel: torch.Tensor, alpha: torch.Tensor, colour: torch.Tensor) -> torch.Tensor:
    """Paint strokes given by their coverage ``alpha`` at flat pixels ``pixel`` ``(B, k, n)`` (each
    pixel once per stroke; pixels with no coverage may repeat) in ``colour`` ``(B, k, 3)``, in
    order, onto a copy of ``canvas`` ``(B, 3, H, W)`` — as the renderer composites them, without
    measuring their coverage again (``planners/greedy/exact.py`` already has it). A stroke that inks no
    pixel another one does is painted alike in any order, so those are all added at once; the
    others one after another."""
    b, _, h, w = canvas.shape
    k, n = alpha.shape[1:]
    out = canvas.reshape(b, 3, h * w).clone()
    flat = pixel.reshape(b, k * n)
    inked = alpha > 0
    covered = alpha.new_zeros(b, h * w).scatter_add_(1, flat, inked.view(b, k * n).to(alpha.dtype))
    shared = (covered.gather(1, flat).view(b, k, n) > 1).logical_and_(inked).any(-1)  # (B, k)
    index = flat[:, None].expand(b, 3, k * n)
    change = out.gather(2, index).view(b, 3, k, n).neg_().add_(colour.transpose(1, 2)[..., None])
    out.scatter_add_(2, index, change.mul_((alpha * shared.logical_not()[..., None])[:, None]).view(b, 3, k * n))
    which, stroke = shared.nonzero().unbind(1)  # row-major: in each painting's stroke order
    if len(which):
        rows = out.unbind(0)
        for i, at, a, c in zip(which.tolist(), pixel[which, stroke].unbind(0), alpha[which, stroke].unbind(0),
                               colour[which, stroke, :, None].unbind(0), strict=True):
            at = at.expand(3, n)
            rows[i].scatter_add_(1, at, (c - rows[i].gather(1, at)).mul_(a))
    return out.view(b, 3, h, w)
