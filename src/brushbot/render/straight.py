"""Coverage of straight strokes, read only where they can colour: scan lines across each.

A stroke whose middle control point is halfway between its ends is a straight capsule, and its
coverage is the renderer's (``render/raster.py``: ``clamp(r + ½ − distance, 0, 1)`` at pixel
centres) without sampling a polyline or measuring a square patch: along the stroke's main axis
(x, or y for a steep one) every pixel column of its extent, and in each the short run of pixels
within reach of it. The fine round scores several nearby strokes of each pick this way
(``agent/exact.py``). (Compositing a bundle this way measured slower than the patch renderer
for the policy's bundles of 5–20 short strokes: 0.7–0.9 ms against 0.55–0.65.)
"""

from __future__ import annotations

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
    reach = radius_px + 0.5  # coverage is 0 from r + ½ on
    ref_a = start.mean(2, keepdim=True)  # (B, k, 1, 2)
    d = end.mean(2, keepdim=True) - ref_a
    ends = torch.cat([start, end], 2) - ref_a  # (B, k, 2m, 2) from the mean stroke's start
    off = torch.addcmul(ends[..., 0] * d[..., 1], ends[..., 1], d[..., 0], value=-1.0).abs_().amax(2)
    band = off / d[..., 0, :].norm(dim=-1).clamp_min(1e-3) + reach  # (B, k): distance from the line
    steep = d[..., 0, 1].abs() > d[..., 0, 0].abs()  # (B, k): scan along y
    du, dv = torch.where(steep[..., None], d[..., 0, :].flip(-1), d[..., 0, :]).unbind(-1)
    a_uv = torch.where(steep[..., None], ref_a[..., 0, :].flip(-1), ref_a[..., 0, :])
    along = torch.where(steep[..., None], ends[..., 1], ends[..., 0]) + a_uv[..., 0:1]  # (B, k, 2m): main axis
    u0 = (along.amin(2) - reach).floor_()  # the first column's boundary
    slope = dv / torch.where(du == 0, torch.ones_like(du), du)
    half = band * slope.square().add_(1.0).sqrt_()  # the band's half height across the main axis
    cols = int(float((along.amax(2) + reach - u0).amax())) + 1
    rows = int(float(half.amax()) * 2) + 2
    u = u0[..., None] + _centres(cols, start.dtype, str(start.device))  # (B, k, cols)
    v_line = torch.addcmul(a_uv[..., 1:2], slope[..., None], u - a_uv[..., 0:1])
    v = (v_line - half[..., None]).floor_()[..., None] + _centres(rows, start.dtype, str(start.device))
    u = u[..., None].expand_as(v)
    px = torch.where(steep[..., None, None], v, u).flatten(2)  # (B, k, n)
    py = torch.where(steep[..., None, None], u, v).flatten(2)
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
    mid = (start + end) / 2.0
    chord = end - start
    length = chord.norm(dim=-1, keepdim=True)  # (B, k, m, 1)
    dot = length < 1e-6  # a dab: any direction measures the distance to its point
    unit = torch.where(dot, chord.new_tensor([1.0, 0.0]), chord / length.clamp_min(1e-6))
    ux, uy = unit.unbind(-1)  # (B, k, m)
    cx, cy = mid.unbind(-1)
    along = torch.stack([ux, uy, -(cx * ux + cy * uy)], -1)  # (B, k, m, 3)
    across = torch.stack([-uy, ux, cx * uy - cy * ux], -1)
    pix = torch.cat([px, py, torch.ones_like(px)], 2)  # (B, k, 3, n)
    st = torch.cat([along, across], 2) @ pix  # (B, k, 2m, n): along, then across
    past = st[:, :, :m].abs_().sub_(length / 2.0).clamp_(min=0.0)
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
    measuring their coverage again (``agent/exact.py`` already has it). A stroke that inks no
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
    for i, j in shared.nonzero().tolist():  # row-major: in each painting's stroke order
        at = pixel[i, j].expand(3, n)
        out[i].scatter_add_(1, at, (colour[i, j, :, None] - out[i].gather(1, at)).mul_(alpha[i, j]))
    return out.view(b, 3, h, w)
