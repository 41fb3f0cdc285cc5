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
from brushbot.render.cache import cached_tensors

#: Polyline segments approximating the curve. A curve ≤ half the canvas long bends little; with 8
#: segments the chord error stays under a quarter pixel at 128 px.
SEGMENTS = 8


@cached_tensors(maxsize=16)
def bernstein(samples: int, dtype: torch.dtype, device: str) -> torch.Tensor:
    """``(samples + 1, 3)`` weights of the three control points at evenly spaced parameters, so a
    whole batch of curves is sampled by one matrix product (a dozen small operations otherwise,
    which is what a painting's per-bundle time goes to)."""
    t = torch.linspace(0.0, 1.0, samples + 1, dtype=torch.float64)[:, None]
    u = 1.0 - t
    return torch.cat([u * u, 2.0 * u * t, t * t], dim=1).to(dtype=dtype, device=device)


def curve_samples(ctrl: torch.Tensor, segments: int = SEGMENTS) -> torch.Tensor:
    """Points along quadratic Béziers: ``(..., 3, 2)`` → ``(..., segments + 1, 2)``."""
    return bernstein(segments, ctrl.dtype, str(ctrl.device)) @ ctrl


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
    segments: int = SEGMENTS, direct_below: int = 60_000,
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
        need = int(math.ceil(float((hi - lo).amax()))) + 2 if n else 2  # = max of _needed_side
        fit = min(patch, -(-need // 4) * 4)
        ph, pw = min(fit, height), min(fit, width)
        half = torch.tensor([pw / 2.0, ph / 2.0], dtype=dt, device=dev)
        top = torch.tensor([width - pw, height - ph], dtype=dt, device=dev)
        origin = ((lo + hi) / 2.0 - half).round().clamp(min=torch.zeros_like(top), max=top).long()  # (N, 2)
    if n * segments * ph * pw < direct_below:
        return _direct_coverage(pts, origin, radius_px, ph, pw), origin
    with torch.no_grad():
        a, b = p[:, :-1], p[:, 1:]  # (N, S, 2) segment ends
        extent = float((a - b).abs().amax()) + 2.0 * (radius_px + 1.0) if n else 1.0
        q = max(2, min(int(math.ceil(extent)) + 1, max(ph, pw)))
        qh, qw = min(q, ph), min(q, pw)
        half = torch.tensor([qw / 2.0, qh / 2.0], dtype=dt, device=dev)
        top = torch.tensor([pw - qw, ph - qh], dtype=dt, device=dev)
        # each segment's window (x, y) inside the patch, centred on the segment
        corner = ((a + b) / 2.0 - origin[:, None, :] - half).round().clamp(min=torch.zeros_like(top), max=top).long()
        win = (corner[..., 1] * pw + corner[..., 0])[..., None] + _patch_offsets(qh, qw, pw, str(dev))  # (N, S, q²)
    # Geometry relative to each segment window, so the pixel grid is shared.
    base = (origin[:, None, :] + corner).to(dt)  # (N, S, 2)
    dist = torch.sqrt(_segment_dist2(pts, base, qh, qw) + 1e-6)
    cov = (radius_px + 0.5 - dist).clamp(0.0, 1.0)  # (N, S, qh, qw)
    alpha = torch.zeros(n, ph * pw, device=dev, dtype=dt)
    alpha = alpha.scatter_reduce(1, win.reshape(n, -1), cov.reshape(n, -1), reduce="amax")
    return alpha.view(n, ph, pw), origin


@cached_tensors(maxsize=64)
def _pixel_centres(qh: int, qw: int, dtype: torch.dtype, device: str) -> tuple[torch.Tensor, torch.Tensor]:
    """x ``(1, 1, 1, qw)`` and y ``(1, 1, qh, 1)`` of the pixel centres of a ``qh × qw`` grid."""
    gx = (torch.arange(qw, dtype=dtype, device=device) + 0.5).view(1, 1, 1, qw)
    gy = (torch.arange(qh, dtype=dtype, device=device) + 0.5).view(1, 1, qh, 1)
    return gx, gy


def _segment_dist2(pts: torch.Tensor, base: torch.Tensor, qh: int, qw: int) -> torch.Tensor:
    """Squared distance ``(N, S, qh, qw)`` from each pixel centre of a ``qh × qw`` grid placed at
    ``base`` ``(N, S, 2)`` to each polyline segment of ``pts`` ``(N, S+1, 2)``.

    Written for few tensor operations (fused multiply-adds, the grid cached): a painting's
    per-bundle time goes to the count of small operations, not to arithmetic."""
    gx, gy = _pixel_centres(qh, qw, pts.dtype, str(pts.device))
    start = pts[:, :-1]
    ab = pts[:, 1:] - start
    abn = ab / ((ab * ab).sum(-1, keepdim=True) + 1e-9)  # direction over squared length
    ax, ay = (start - base)[..., None, None].unbind(2)  # (N, S, 1, 1) each
    abx, aby = ab[..., None, None].unbind(2)
    nx, ny = abn[..., None, None].unbind(2)
    qx, qy = gx - ax, gy - ay
    t = torch.addcmul(qx * nx, qy, ny).clamp(0.0, 1.0)  # where along the segment is nearest
    dx = torch.addcmul(qx, t, abx, value=-1.0)
    dy = torch.addcmul(qy, t, aby, value=-1.0)
    return torch.addcmul(dx * dx, dy, dy)


def _direct_coverage(pts: torch.Tensor, origin: torch.Tensor, radius_px: float, ph: int, pw: int) -> torch.Tensor:
    """Coverage ``(N, ph, pw)`` from the distance to the nearest polyline segment, every segment
    measured over the whole patch."""
    dist = torch.sqrt(_segment_dist2(pts, origin[:, None, :].to(pts.dtype), ph, pw).amin(1) + 1e-6)
    return (radius_px + 0.5 - dist).clamp(0.0, 1.0)


@cached_tensors(maxsize=64)
def _patch_offsets(ph: int, pw: int, width: int, device: str) -> torch.Tensor:
    """Flat canvas offsets ``(ph·pw,)`` of a patch's pixels from its top-left pixel."""
    iy = torch.arange(ph, device=device)[:, None] * width
    return (iy + torch.arange(pw, device=device)[None, :]).reshape(-1)


def patch_index(origin: torch.Tensor, ph: int, pw: int, width: int) -> torch.Tensor:
    """Flat canvas indices ``(N, ph·pw)`` of each patch's pixels."""
    corner = origin[:, 1] * width + origin[:, 0]
    return corner[:, None] + _patch_offsets(ph, pw, width, str(origin.device))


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
