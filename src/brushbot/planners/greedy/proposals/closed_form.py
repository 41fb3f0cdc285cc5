"""The closed-form gain of a straight stroke: weighted L2, from means of a few per-pixel sums.

For a hard stroke painted with the mean target colour c under it, the weighted L2 gain over its
band is mean(w·e²) − mean(w·(y − c)²) with Σ w(y − c)² = Σ w y² − 2c Σ w y + c² Σ w: so nine
per-pixel features (:func:`closed_form_features`) and their means along a line rate a stroke.
With no learning at all this finds good strokes; it misjudges nearby ones against each other,
which the exact round (``planners/greedy/exact.py``) settles at paint time.
"""

from __future__ import annotations

import torch

from brushbot.render.cache import cached_tensors

#: Channels of the closed-form features: w·Σe², w·Σy², w·y (3), w, y (3), with w the content mask
#: (1 without one), e = canvas − target, y the target.
CLOSED_FORM = 9


def closed_form_features(x: torch.Tensor) -> torch.Tensor:
    """The per-pixel quantities a stroke's weighted L2 gain is made of, from an observation
    ``(B, 9[+1], s, s)`` → ``(B, CLOSED_FORM, s, s)``."""
    canvas, target = x[:, 0:3], x[:, 3:6]
    w = x[:, 9:10] if x.shape[1] > 9 else torch.ones_like(x[:, :1])
    return torch.cat([w * (canvas - target).pow(2).sum(1, keepdim=True), target_sums(target, w)], 1)


def target_sums(target: torch.Tensor, w: torch.Tensor) -> torch.Tensor:
    """The channels of :func:`closed_form_features` that depend on the target alone (all but the
    first): w·Σy², w·y (3), w, y (3)."""
    return torch.cat([w * target.pow(2).sum(1, keepdim=True), w * target, w, target], 1)



def closed_form_gain(m: torch.Tensor, inside: torch.Tensor | None = None) -> torch.Tensor:
    """Weighted L2 gain per pixel of a line's band of a hard stroke painted with the mean target
    colour c, mean(w·e²) − mean(w·(y − c)²), from line means ``(..., CLOSED_FORM)`` of
    :func:`closed_form_features`: Σ w(y − c)² = Σ w y² − 2c Σ w y + c² Σ w, c = mean(y).

    ``inside`` ``(...)`` is the fraction of the line's samples that lie on the picture (the means
    count the rest as zeros): the colour is then the mean over that part, and the gain per pixel
    of the whole line (the part off the picture gains nothing). Without it a stroke reaching past
    the border was rated as if painted in a colour darkened by the missing samples: the strokes
    along the border, the best ones late in a painting, were rated worst."""
    wy, w, y = m[..., 2:5], m[..., 5:6], m[..., 6:9]
    if inside is not None:
        y = y / inside.clamp_min(1e-3)[..., None]
    # written for few tensor operations: a painting's time goes to their count
    return (y * torch.addcmul(2 * wy, y, w, value=-1.0)).sum(-1) + (m[..., 0] - m[..., 1])


#: A gain map's features are box-blurred over this many pixels of the 64² observation: the
#: brush's width (0.05 of the canvas, 3.2 px there). Measured: no blur 0.0082, 3 px 0.0053
#: (MSE, 8 faces, no local round, round ends not counted).
FINE_BLUR = 3


@cached_tensors(maxsize=8)
def box_blur(size: int, device: str) -> torch.Tensor:
    """``(size, size)``: ``B @ x @ Bᵀ`` is the mean over each pixel's :data:`FINE_BLUR`² box, as
    far as it lies in the picture (a separable average with the padding not counted)."""
    i = torch.arange(size)
    band = ((i[:, None] - i[None, :]).abs() <= FINE_BLUR // 2).double()
    return (band / band.sum(1, keepdim=True)).float().to(device)


def stroke_area_units(length: torch.Tensor, brush_width: float) -> torch.Tensor:
    """Map units (loss decrease per pixel and channel × 1000, over 3 channels) of a per-pixel gain
    over the area of a stroke ``length`` long (canvas units): its band and its two round ends (a
    disc of the brush's width; short strokes were under-rated without them)."""
    area = length * brush_width + torch.pi * (brush_width / 2) ** 2
    return area * 1000.0 / 3

