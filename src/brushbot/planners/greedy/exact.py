"""Exact gains of straight strokes around each pick of a bundle, at the canvas's resolution.

The gain map rates strokes from blurred line means at the observation's resolution: good enough
to find a stroke, not to tell apart the nearby variants of one (a pixel's shift, a few degrees,
a few pixels of length). Scoring those exactly — the renderer's own coverage on the full-size
canvas, with the colour the stroke will be painted in — is cheap enough because all variants of
a pick lie close to each other: only the pixels near them are read
(:func:`~brushbot.render.straight.scan_pixels`), the coverage of each variant there, then every
sum the gain needs from one batched matrix product.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from brushbot.objectives.losses import reward
from brushbot.render.straight import capsule_coverage, scan_pixels

#: Picks are scored in groups of similar length, each read over as many pixels as its longest
#: needs (one long stroke would otherwise pad every pick to its size): groups of at least this
#: many picks, at most :data:`GROUPS` of them. Measured on the tiles of a 512-px paint (25
#: paintings of 125 strokes in one batch) and on single paintings' bundles of 20.
GROUP_PICKS = 32
GROUPS = 4


@dataclass
class Scored:
    """What scoring the strokes of every pick found, to paint one of each with: per group of
    picks (their numbers, None for all), the pixels read ``(K, n)`` (flat, in their painting),
    every stroke's coverage there ``(K, m, n)`` and its colour ``(K, m, 3)``."""

    parts: list[tuple[torch.Tensor | None, torch.Tensor, torch.Tensor, torch.Tensor]]

    def chosen(self, choice: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """The pixels ``(B, k, n)``, coverage ``(B, k, n)`` and colour ``(B, k, 3)`` of one stroke of
        each pick, its number in ``choice`` ``(B, k)``; a group's spare pixels (where another's
        picks read more) are pixel 0 with no coverage."""
        b, k = choice.shape
        flat = choice.reshape(-1)
        if len(self.parts) == 1:
            _, pixel, alpha, colour = self.parts[0]
            rows = torch.arange(b * k, device=choice.device)
            return pixel.view(b, k, -1), alpha[rows, flat].view(b, k, -1), colour[rows, flat].view(b, k, 3)
        n = max(part[1].shape[-1] for part in self.parts)
        pixel = flat.new_zeros(b * k, n)
        alpha = self.parts[0][2].new_zeros(b * k, n)
        colour = self.parts[0][3].new_empty(b * k, 3)
        for picks, pix, cov, col in self.parts:
            rows = torch.arange(len(picks), device=choice.device)
            pixel[picks, :pix.shape[-1]] = pix
            alpha[picks, :pix.shape[-1]] = cov[rows, flat[picks]]
            colour[picks] = col[rows, flat[picks]]
        return pixel.view(b, k, n), alpha.view(b, k, n), colour.view(b, k, 3)


@dataclass
class ChosenStrokes:
    """The stroke an exact round chose for each pick: ``start``, ``end`` ``(B, k, 2)`` and chord
    length ``(B, k, 1)`` in canvas units, direction ``(B, k, 1)`` (a fraction of a turn), with
    what painting it needs: its pixels, coverage there ``(B, k, n)`` and colour ``(B, k, 3)``
    (:func:`~brushbot.render.straight.paint_pixels`)."""

    start: torch.Tensor
    end: torch.Tensor
    turn: torch.Tensor
    chord: torch.Tensor
    pixel: torch.Tensor
    alpha: torch.Tensor
    colour: torch.Tensor

    def ctrl(self) -> torch.Tensor:
        """Their control points ``(B, k, 3, 2)`` (canvas units): straight strokes."""
        return torch.stack([self.start, (self.start + self.end) / 2.0, self.end], 2)

    def action(self, max_length: float) -> torch.Tensor:
        """The 6-number actions ``(B, k, 6)`` that decode to them (``planners.actions.decode``)."""
        flat = torch.full_like(self.turn, 0.5)  # no bend, no shift
        return torch.cat([self.start, self.turn, self.chord / max_length, flat, flat], -1)


def straight_gains(canvas: torch.Tensor, target: torch.Tensor, weight: torch.Tensor, start: torch.Tensor,
                   end: torch.Tensor, radius_px: float, loss: str = "l2",
                   keep: bool = False, palette: torch.Tensor | None = None
                   ) -> torch.Tensor | tuple[torch.Tensor, Scored]:
    """Weighted gains ``(B, k, m)`` of painting, alone on ``canvas`` ``(B, 3, H, W)``, each of
    ``m`` straight strokes per pick ``start``–``end`` ``(B, k, m, 2)`` (pixels), in the colour
    :func:`~brushbot.render.fitted.composite_fitted` gives it (the mean target under its
    coverage) or, with ``palette`` ``(K, 3)``, in the paint nearest that colour (a stroke is
    judged in the paint it will be painted in): Σ w·(err(canvas) − err(painted)) over pixels and
    channels, with ``weight`` ``(B, 1, H, W)`` and err the per-pixel error of ``loss``
    (:func:`~brushbot.objectives.losses.pixel_error`; the mask, for a cm- loss, is ``weight``).
    L2 is computed from a few sums per stroke, any other loss by its reward's
    :meth:`~brushbot.objectives.losses.Reward.stroke_gains`. With ``keep``, also
    what was found to paint them with (:class:`Scored`)."""
    b, _, h, w = canvas.shape
    k, m = start.shape[1:3]
    # every pick of the batch in one row, reading its own painting's pixels
    planes = torch.cat([canvas, target, weight.to(canvas.dtype)], 1).reshape(b, 7, h * w)
    planes = planes.transpose(0, 1).reshape(1, 7, b * h * w)
    offset = (torch.arange(b, device=start.device) * (h * w)).repeat_interleave(k)
    start, end = start.reshape(1, b * k, m, 2), end.reshape(1, b * k, m, 2)
    groups = min(GROUPS, b * k // GROUP_PICKS)
    if groups < 2:
        gains, found = _gains(planes, start, end, offset, radius_px, h, w, loss, palette)
        return (gains.view(b, k, m), Scored([(None, *found)])) if keep else gains.view(b, k, m)
    extent = (torch.maximum(start, end).amax(2) - torch.minimum(start, end).amin(2)).amax(-1)[0]  # (B·k,)
    gains = start.new_empty(b * k, m)
    parts = []
    for part in extent.argsort().chunk(groups):
        gains[part], found = _gains(planes, start[:, part], end[:, part], offset[part], radius_px, h, w, loss,
                                    palette)
        parts.append((part, *found))
    return (gains.view(b, k, m), Scored(parts)) if keep else gains.view(b, k, m)


def _gains(planes: torch.Tensor, start: torch.Tensor, end: torch.Tensor, offset: torch.Tensor, radius_px: float,
           h: int, w: int, loss: str, palette: torch.Tensor | None
           ) -> tuple[torch.Tensor, tuple[torch.Tensor, torch.Tensor, torch.Tensor]]:
    """:func:`straight_gains` ``(K, m)`` of picks ``(1, K, m, 2)`` whose paintings' pixels start at
    ``offset`` ``(K,)`` in ``planes`` ``(1, 7, ·)`` (canvas, target, weight), and the pixels
    ``(K, n)``, coverage ``(K, m, n)`` and colours ``(K, m, 3)`` behind them."""
    k, m = start.shape[1:3]
    flat, px, py = scan_pixels(start, end, radius_px, h, w)
    n = flat.shape[-1]
    idx = (flat + offset[:, None]).view(1, 1, k * n)
    o, y, wt = planes.gather(2, idx.expand(1, 7, k * n)).view(7, k, n).split((3, 3, 1), 0)
    # per pixel, what Σα·(…) (8) and Σα²·(…) (5) need (e = canvas − target, o = canvas)
    we, wo = wt * (o - y), wt * o
    by_alpha = torch.cat([y, torch.ones_like(wt), we, (we * o).sum(0, keepdim=True)], 0)  # (8, k, n)
    by_square = torch.cat([wt, wo, (wo * o).sum(0, keepdim=True)], 0)  # (5, k, n)
    both = capsule_coverage(px, py, start, end, radius_px)[0]  # (k, 2m, n): α², then α
    # each product on its own half (the two at once measured twice the time), pixel-major operands
    s1 = torch.bmm(by_alpha.transpose(0, 1), both[:, m:].transpose(1, 2)).transpose(1, 2)  # (k, m, 8)
    s2 = torch.bmm(by_square.transpose(0, 1), both[:, :m].transpose(1, 2)).transpose(1, 2)  # (k, m, 5)
    # the rest on a few numbers per stroke, in numpy (each operation a fraction of a torch one's cost)
    s1, s2 = s1.cpu().numpy(), s2.cpu().numpy()
    colour = np.clip(s1[..., 0:3] / np.maximum(s1[..., 3:4], np.float32(1e-6)), 0.0, 1.0)  # (k, m, 3)
    if palette is not None:  # the paint nearest the fitted colour: for an opaque stroke, the least squared error
        paints = palette.cpu().numpy().astype(np.float32)
        colour = paints[((colour[..., None, :] - paints) ** 2).sum(-1).argmin(-1)]
    # Σ w[e² − (e + α(c − o))²] = −Σ w[2αe(c − o) + α²(c − o)²], expanded in the sums above
    lin = np.float32(2.0) * ((colour * s1[..., 4:7]).sum(-1) - s1[..., 7])
    quad = (colour * colour).sum(-1) * s2[..., 0] - np.float32(2.0) * (colour * s2[..., 1:4]).sum(-1) + s2[..., 4]
    gains, colour = (torch.from_numpy(x).to(start.device) for x in (-(lin + quad), colour))
    scored = reward(loss)
    if not scored.closed_form:  # no closed form: the reward's own gains on the strokes' pixels
        gains = scored.stroke_gains(o, y, wt[0], both[:, m:], colour)
    return gains, (flat[0], both[:, m:], colour)
