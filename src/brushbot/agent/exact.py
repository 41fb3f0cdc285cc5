"""Exact gains of straight strokes around each pick of a bundle, at the canvas's resolution.

The fine map rates strokes from blurred line means at the observation's resolution: good enough
to find a stroke, not to tell apart the nearby variants of one (a pixel's shift, a few degrees,
a few pixels of length). Scoring those exactly — the renderer's own coverage on the full-size
canvas, with the colour the stroke will be painted in — is cheap enough because all variants of
a pick lie close to each other: only the pixels near them are read (:func:`near_pixels`), the
coverage of each variant there, then every sum the gain needs as two batched matrix products.
A straight stroke's polyline is its chord, so its coverage here is the renderer's
(``render/raster.py``: ``clamp(r + ½ − distance, 0, 1)``, pixel centres at +½).
"""

from __future__ import annotations

import torch

from brushbot.render.cache import cached_tensors


@cached_tensors(maxsize=32)
def _centres(n: int, dtype: torch.dtype, device: str) -> torch.Tensor:
    """``(n,)``: 0.5, 1.5, …: pixel centres from a pixel boundary."""
    return torch.arange(n, dtype=dtype, device=device) + 0.5


def near_pixels(start: torch.Tensor, end: torch.Tensor, radius_px: float, height: int,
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
    reach = radius_px + 1.0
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
    uv = torch.stack([u[..., None].expand_as(v), v], -1).flatten(2, 3)  # (B, k, n, 2)
    xy = torch.where(steep[..., None, None], uv.flip(-1), uv)
    on = ((xy > 0) & (xy < xy.new_tensor([width, height]))).all(-1)  # (B, k, n)
    ij = xy.long()
    flat = (ij[..., 1] * width + ij[..., 0]).masked_fill_(~on, 0)
    xy = xy.masked_fill_(~on[..., None], -1e4)
    return flat, xy[..., 0][:, :, None], xy[..., 1][:, :, None]


def straight_gains(canvas: torch.Tensor, target: torch.Tensor, weight: torch.Tensor, start: torch.Tensor,
                   end: torch.Tensor, radius_px: float) -> torch.Tensor:
    """Weighted L2 gains ``(B, k, m)`` of painting, alone on ``canvas`` ``(B, 3, H, W)``, each of
    ``m`` straight strokes per pick ``start``–``end`` ``(B, k, m, 2)`` (pixels), in the colour
    :func:`~brushbot.render.fitted.composite_fitted` gives it (the mean target under its
    coverage): Σ w·((canvas − target)² − (painted − target)²) over pixels and channels, with
    ``weight`` ``(B, 1, H, W)``."""
    b, _, h, w = canvas.shape
    k, m = start.shape[1:3]
    flat, px, py = near_pixels(start, end, radius_px, h, w)
    n = flat.shape[-1]
    planes = torch.cat([canvas, target, weight.to(canvas.dtype)], 1).reshape(b, 7, h * w)
    o, y, wt = planes.gather(2, flat.view(b, 1, k * n).expand(b, 7, k * n)).view(b, 7, k, n).split((3, 3, 1), 1)
    alpha = _coverage(px, py, start, end, radius_px)  # (B, k, n, m)
    # per pixel: what Σα·(…) and Σα²·(…) need (e = canvas − target, o = canvas)
    we = wt * (o - y)
    first = torch.cat([y, torch.ones_like(wt), we, (we * o).sum(1, keepdim=True)], 1)  # (B, 8, k, n)
    wo = wt * o
    second = torch.cat([wt, wo, (wo * o).sum(1, keepdim=True)], 1)  # (B, 5, k, n)
    at = alpha.transpose(-1, -2)  # (B, k, m, n)
    s1 = at @ first.permute(0, 2, 3, 1)  # (B, k, m, 8)
    s2 = (at * at) @ second.permute(0, 2, 3, 1)  # (B, k, m, 5)
    colour = (s1[..., 0:3] / s1[..., 3:4].clamp_min(1e-6)).clamp(0.0, 1.0)  # (B, k, m, 3)
    # Σ w[e² − (e + α(c − o))²] = −Σ w[2αe(c − o) + α²(c − o)²], expanded in the sums above
    lin = 2.0 * ((colour * s1[..., 4:7]).sum(-1) - s1[..., 7])
    quad = (colour * colour).sum(-1) * s2[..., 0] - 2.0 * (colour * s2[..., 1:4]).sum(-1) + s2[..., 4]
    return -(lin + quad)


def _coverage(px: torch.Tensor, py: torch.Tensor, start: torch.Tensor, end: torch.Tensor,
              radius_px: float) -> torch.Tensor:
    """The renderer's coverage ``(B, k, n, m)`` of ``m`` capsules ``start``–``end`` ``(B, k, m, 2)``
    at pixel centres ``px``, ``py`` ``(B, k, 1, n)``: each pixel's coordinates along and across
    every stroke by one matrix product, then the distance to the stroke from the across part
    and what lies past an end. (The renderer's ``sqrt(d² + 1e-6)`` differs by under 1e-6 px
    where it matters, at the edge.)"""
    b, k, m, _ = start.shape
    mid = (start + end) / 2.0
    chord = end - start
    length = chord.norm(dim=-1, keepdim=True)  # (B, k, m, 1)
    ux, uy = (chord / length.clamp_min(1e-9)).unbind(-1)  # (B, k, m)
    cx, cy = mid.unbind(-1)
    along = torch.stack([ux, uy, -(cx * ux + cy * uy)], -2)  # (B, k, 3, m)
    across = torch.stack([-uy, ux, cx * uy - cy * ux], -2)
    pix = torch.cat([px, py, torch.ones_like(px)], 2).transpose(-1, -2)  # (B, k, n, 3)
    st = pix @ torch.cat([along, across], -1)  # (B, k, n, 2m)
    past = st[..., :m].abs_().sub_(length[..., 0][:, :, None] / 2.0).clamp_(min=0.0)
    across2 = st[..., m:].square()
    return across2.addcmul_(past, past).sqrt_().neg_().add_(radius_px + 0.5).clamp_(0.0, 1.0)
