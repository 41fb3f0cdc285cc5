"""Differentiable batch rasteriser for fixed-width opaque Bézier strokes (torch).

Each stroke is drawn as the set of pixels within half a brush width of its centre line, with a
one-pixel linear anti-aliased edge, and composited opaquely (``c ← c·(1−α) + colour·α``).
Only a fixed-size patch around each stroke is touched: a stroke is at most ``max_length`` long,
so its bounding box is at most ``max_length + width`` wide, a small part of the canvas. Gradients
flow to the control points and the colour.
"""

from __future__ import annotations

import math

import torch

from brushbot.core.brush import Brush

#: Polyline segments approximating the curve. A curve ≤ half the canvas long bends little; with 8
#: segments the chord error stays under a quarter pixel at 128 px.
SEGMENTS = 8


def curve_samples(ctrl: torch.Tensor, segments: int = SEGMENTS) -> torch.Tensor:
    """Points along quadratic Béziers: ``(..., 3, 2)`` → ``(..., segments + 1, 2)``."""
    t = torch.linspace(0.0, 1.0, segments + 1, dtype=ctrl.dtype, device=ctrl.device)[:, None]
    u = 1.0 - t
    p0, p1, p2 = ctrl[..., 0:1, :], ctrl[..., 1:2, :], ctrl[..., 2:3, :]
    return u * u * p0 + 2.0 * u * t * p1 + t * t * p2


def _coverage_box(pts: torch.Tensor, radius_px: float) -> tuple[torch.Tensor, torch.Tensor]:
    """Corners ``(N, 2)`` of the box a polyline ``(N, S+1, 2)`` can colour: brush radius plus the
    anti-aliased edge."""
    return pts.amin(dim=1) - radius_px - 1.0, pts.amax(dim=1) + radius_px + 1.0


def _needed_side(lo: torch.Tensor, hi: torch.Tensor) -> torch.Tensor:
    """Side ``(N,)`` of the smallest square patch that holds each box, rounding of the patch
    origin included."""
    return (hi - lo).amax(dim=-1).ceil().long() + 2


def stroke_extent(ctrl_px: torch.Tensor, radius_px: float, segments: int = SEGMENTS) -> torch.Tensor:
    """Side in pixels ``(N,)`` of the smallest square patch that holds each stroke's coverage;
    :func:`alpha_patches` never needs more than the largest of these."""
    with torch.no_grad():
        return _needed_side(*_coverage_box(curve_samples(ctrl_px, segments), radius_px))


def patch_size(brush: Brush, width_px: int) -> int:
    """Side of the square patch that always holds one stroke at this resolution."""
    return int(math.ceil((brush.max_length + brush.width) * width_px)) + 3


def alpha_patches(
    ctrl_px: torch.Tensor, radius_px: float, patch: int, height: int, width: int,
    segments: int = SEGMENTS, direct_below: int = 40_000,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Coverage of each stroke inside its patch.

    ``ctrl_px``: ``(N, 3, 2)`` control points in pixels (x right, y down; pixel centres at +0.5).
    Returns ``alpha`` ``(N, ph, pw)`` and the patch origins ``(N, 2)`` as (x, y) integer pixels;
    the patch is at most ``patch`` square and no larger than the strokes need.

    The stroke is the union of capsules around its polyline segments. Each capsule is evaluated
    only in a small window around its own segment and the windows are merged with a max (coverage
    falls monotonically with distance, so max coverage = min distance). This touches ~20× fewer
    pixels than measuring every segment over the whole stroke box. Small calls (fewer than
    ``direct_below`` segment-pixel pairs over whole patches: a few short strokes, as one
    painting's bundle often is at paint time) measure every segment over the patch instead: the
    same coverage in a third of the tensor operations, which is what such calls spend their time
    on (the threshold was measured on bundles of the bundled cm-l1 policy).
    """
    n = ctrl_px.shape[0]
    dev, dt = ctrl_px.device, ctrl_px.dtype
    pts = curve_samples(ctrl_px, segments)  # (N, S+1, 2)
    with torch.no_grad():
        p = pts.detach()
        lo, hi = _coverage_box(p, radius_px)
        # Shrink the patch to what these strokes need (a multiple of 4 px): short strokes, the
        # common case at paint time, then touch a fraction of the worst-case patch.
        need = int(_needed_side(lo, hi).max()) if n else 2
        fit = min(patch, -(-need // 4) * 4)
        ph, pw = min(fit, height), min(fit, width)
        centre = (lo + hi) / 2.0
        ox = (centre[:, 0] - pw / 2.0).round().clamp(0, width - pw).long()
        oy = (centre[:, 1] - ph / 2.0).round().clamp(0, height - ph).long()
        origin = torch.stack([ox, oy], dim=1)  # (N, 2)
    if n * segments * ph * pw < direct_below:
        return _direct_coverage(pts, origin, radius_px, ph, pw), origin
    with torch.no_grad():
        seg_lo = torch.minimum(p[:, :-1], p[:, 1:]) - radius_px - 1.0  # (N, S, 2)
        seg_hi = torch.maximum(p[:, :-1], p[:, 1:]) + radius_px + 1.0
        extent = float((seg_hi - seg_lo).amax()) if n else 1.0
        q = max(2, min(int(math.ceil(extent)) + 1, max(ph, pw)))
        qh, qw = min(q, ph), min(q, pw)
        seg_c = (seg_lo + seg_hi) / 2.0 - origin[:, None, :].to(dt)
        sx = (seg_c[..., 0] - qw / 2.0).round().clamp(0, pw - qw).long()  # (N, S) in the patch
        sy = (seg_c[..., 1] - qh / 2.0).round().clamp(0, ph - qh).long()
        ix = torch.arange(qw, device=dev)
        iy = torch.arange(qh, device=dev)
        win = ((sy[..., None, None] + iy.view(1, 1, qh, 1)) * pw
               + sx[..., None, None] + ix.view(1, 1, 1, qw))  # (N, S, qh, qw) flat patch index
    # Geometry relative to each segment window, so the pixel grid is shared.
    base = (origin[:, None, :] + torch.stack([sx, sy], dim=-1)).to(dt)  # (N, S, 2)
    dist = torch.sqrt(_segment_dist2(pts, base, qh, qw) + 1e-6)
    cov = (radius_px + 0.5 - dist).clamp(0.0, 1.0)  # (N, S, qh, qw)
    alpha = torch.zeros(n, ph * pw, device=dev, dtype=dt)
    alpha = alpha.scatter_reduce(1, win.reshape(n, -1), cov.reshape(n, -1), reduce="amax")
    return alpha.view(n, ph, pw), origin


def _segment_dist2(pts: torch.Tensor, base: torch.Tensor, qh: int, qw: int) -> torch.Tensor:
    """Squared distance ``(N, S, qh, qw)`` from each pixel centre of a ``qh × qw`` grid placed at
    ``base`` ``(N, S, 2)`` to each polyline segment of ``pts`` ``(N, S+1, 2)``."""
    dt = pts.dtype
    a = pts[:, :-1, :] - base
    ab = pts[:, 1:, :] - pts[:, :-1, :]
    inv_len2 = 1.0 / (ab.pow(2).sum(-1) + 1e-9)
    gx = (torch.arange(qw, device=pts.device, dtype=dt) + 0.5).view(1, 1, 1, qw)
    gy = (torch.arange(qh, device=pts.device, dtype=dt) + 0.5).view(1, 1, qh, 1)
    qx = gx - a[..., 0, None, None]
    qy = gy - a[..., 1, None, None]
    abx, aby = ab[..., 0, None, None], ab[..., 1, None, None]
    t = ((qx * abx + qy * aby) * inv_len2[..., None, None]).clamp(0.0, 1.0)
    dx = qx - t * abx
    dy = qy - t * aby
    return dx * dx + dy * dy


def _direct_coverage(pts: torch.Tensor, origin: torch.Tensor, radius_px: float, ph: int, pw: int) -> torch.Tensor:
    """Coverage ``(N, ph, pw)`` from the distance to the nearest polyline segment, every segment
    measured over the whole patch."""
    dist = torch.sqrt(_segment_dist2(pts, origin[:, None, :].to(pts.dtype), ph, pw).amin(1) + 1e-6)
    return (radius_px + 0.5 - dist).clamp(0.0, 1.0)


def patch_index(origin: torch.Tensor, ph: int, pw: int, width: int) -> torch.Tensor:
    """Flat canvas indices ``(N, ph·pw)`` of each patch's pixels."""
    iy = torch.arange(ph, device=origin.device)
    ix = torch.arange(pw, device=origin.device)
    rows = (origin[:, 1, None] + iy[None, :]) * width  # (N, ph)
    cols = origin[:, 0, None] + ix[None, :]  # (N, pw)
    return (rows[:, :, None] + cols[:, None, :]).reshape(len(origin), ph * pw)


def to_pixels(ctrl: torch.Tensor, width_px: int) -> torch.Tensor:
    """Canvas units (width = 1) → pixel coordinates."""
    return ctrl * float(width_px)


def composite(
    canvas: torch.Tensor, ctrl: torch.Tensor, rgb: torch.Tensor, brush: Brush,
    segments: int = SEGMENTS,
) -> torch.Tensor:
    """Paint strokes onto canvases in order.

    ``canvas``: ``(B, 3, H, W)``; ``ctrl``: ``(B, K, 3, 2)`` in canvas units; ``rgb``: ``(B, K, 3)``.
    Returns the new canvases (the input is not modified); differentiable in all three inputs.
    """
    b, _, h, w = canvas.shape
    k = ctrl.shape[1]
    if k == 0:
        return canvas
    patch = patch_size(brush, w)
    radius = brush.radius * w
    alpha, origin = alpha_patches(to_pixels(ctrl.reshape(b * k, 3, 2), w), radius, patch, h, w, segments)
    ph, pw = alpha.shape[-2:]
    idx = patch_index(origin, ph, pw, w).view(b, k, 1, ph * pw).expand(b, k, 3, ph * pw)
    alpha = alpha.view(b, k, 1, ph * pw)
    flat = canvas.reshape(b, 3, h * w)
    for i in range(k):  # strokes are opaque, so order matters; the batch is painted together
        ids = idx[:, i]
        a = alpha[:, i]
        old = flat.gather(2, ids)
        new = old + (rgb[:, i, :, None] - old) * a
        flat = flat.scatter(2, ids, new)
    return flat.view(b, 3, h, w)


def blank(batch: int, height: int, width: int, background: tuple[float, float, float] = (1.0, 1.0, 1.0),
          device: str | torch.device = "cpu", dtype: torch.dtype = torch.float32) -> torch.Tensor:
    """Canvases filled with the background colour (white paper by default)."""
    bg = torch.tensor(background, dtype=dtype, device=device).view(1, 3, 1, 1)
    return bg.expand(batch, 3, height, width).clone()
