"""Palettes: the paints chosen from a photo (k-means) and CIEDE2000 mapping of colours to them.

A palette colour's ``share`` is the part of the paint laid that it is, i.e. how much of that
paint to mix. OpenCV does the clustering (``cv2.kmeans``, k-means++ seeding, best of 2 runs) and
scikit-image the colour science. (scikit-learn's KMeans found palettes as compact — same Lab
inertia within 0.1 % on the examples, lower in two cases — but its import alone took ~0.9 s of
every ``brushbot paint``, a fifth of the 5-s budget; OpenCV is loaded anyway.)
"""

from __future__ import annotations

import cv2
import numpy as np
from skimage.color import deltaE_ciede2000, lab2rgb, rgb2lab

from brushbot.core.painting import PaletteColor

#: Pixels sampled for clustering, and k-means restarts (the most compact one is kept) with the
#: iteration limit of each. 8,000 pixels and 2 runs choose the example's 10 paints in 0.10 s
#: against 0.50 s for 20,000 and 4; the default 512-px paints of the two examples and BSDS 100075,
#: 100080 end at MSE 0.00536 / 0.00485 / 0.00365 / 0.00131 against 0.00534 / 0.00501 / 0.00365 /
#: 0.00130.
SAMPLE_PIXELS = 8_000
ATTEMPTS, MAX_ITER = 2, 300


def kmeans(points: np.ndarray, k: int, seed: int = 0,
           weight: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Cluster ``points`` ``(N, D)`` into ``k`` groups: centres ``(k, D)`` and each point's label.

    ``weight`` ``(N,)`` makes a point count that many times over: OpenCV's k-means takes no
    weights, so the points are repeated in proportion to their weight (about ``SAMPLE_PIXELS``
    copies in all, rounded stochastically so that light points keep their expected share; each
    point of positive weight at least once, so that it can still have a centre of its own).
    """
    pts = np.asarray(points, dtype=np.float32).reshape(len(points), -1)
    data = pts
    if weight is not None:
        w = np.clip(np.asarray(weight, dtype=np.float64).reshape(-1), 0.0, None)
        if w.sum() <= 0:
            w = np.ones(len(pts))
        rng = np.random.default_rng(seed)
        reps = np.floor(w * (SAMPLE_PIXELS / w.sum()) + rng.random(len(w))).astype(np.int64)
        reps[w > 0] = np.maximum(reps[w > 0], 1)  # every painted colour can still get a centre
        if not reps.any():
            reps[:] = 1
        data = np.repeat(pts, reps, axis=0)
    k = int(min(k, len(np.unique(data, axis=0))))
    cv2.setRNGSeed(int(seed))
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, MAX_ITER, 1e-4)
    _, _, centres = cv2.kmeans(data, k, None, criteria, ATTEMPTS, cv2.KMEANS_PP_CENTERS)
    d2 = ((pts[:, None, :] - centres[None]) ** 2).sum(-1)
    return centres.astype(np.float64), d2.argmin(axis=1)


def to_lab(rgb: np.ndarray) -> np.ndarray:
    """sRGB in [0, 1] ``(..., 3)`` → CIE Lab (D65)."""
    rgb = np.clip(np.asarray(rgb, dtype=np.float64), 0.0, 1.0)
    return rgb2lab(rgb.reshape(-1, 1, 3)).reshape(rgb.shape)


def to_rgb(lab: np.ndarray) -> np.ndarray:
    lab = np.asarray(lab, dtype=np.float64)
    return np.clip(lab2rgb(lab.reshape(-1, 1, 3)).reshape(lab.shape), 0.0, 1.0)


def photo_paints(image: np.ndarray, k: int = 10, seed: int = 0) -> list[PaletteColor]:
    """The ``k`` paints to plan with, chosen from the photo before any stroke: k-means in RGB
    (the space the planners' loss is measured in) over the pixels, each weighted by its gradient
    magnitude plus the mean one, so that small detailed parts (a face, an eye) get paints of their
    own rather than the large flat areas taking them all; ``share`` is the weight each covers.

    Measured on the example portrait (128 px, 200 strokes, search planner, every stroke planned in
    these paints): MSE 1.157x the continuous-colour plan's, against 1.164x for unweighted RGB
    k-means, 1.199x for k-means in Lab and 1.395x for snapping a continuous plan's colours to
    k-means of its strokes afterwards.
    """
    if k < 1:
        raise ValueError("a palette needs at least one colour")
    img = np.asarray(image, dtype=np.float32)
    grey = img.mean(-1)
    grad = np.sqrt(cv2.Sobel(grey, cv2.CV_32F, 1, 0) ** 2 + cv2.Sobel(grey, cv2.CV_32F, 0, 1) ** 2).reshape(-1)
    weight = grad + grad.mean() + 1e-6
    pixels = img.reshape(-1, 3)
    if len(pixels) > SAMPLE_PIXELS:  # plenty for k paints; k-means on every pixel of 512² takes seconds
        pick = np.random.default_rng(seed).choice(len(pixels), SAMPLE_PIXELS, replace=False)
        pixels, weight = pixels[pick], weight[pick]
    k_eff = int(min(k, len(np.unique(np.round(pixels, 3), axis=0))))
    centres, labels = kmeans(pixels, k_eff, seed, weight=weight)
    share = np.bincount(labels, weights=weight, minlength=len(centres))
    share = share / max(share.sum(), 1e-12)
    order = np.argsort(-share, kind="stable")
    rgb = np.clip(centres[order], 0.0, 1.0)
    lab = to_lab(rgb)
    return [PaletteColor(rgb=tuple(float(v) for v in rgb[i]), share=float(share[order][i]),
                         lab=tuple(float(v) for v in lab[i])) for i in range(len(rgb))]


def nearest(colors_rgb: np.ndarray, palette: list[PaletteColor]) -> np.ndarray:
    """Index of the palette colour nearest each colour in CIEDE2000 ΔE, vectorised ``(N,)``."""
    colors_rgb = np.asarray(colors_rgb, dtype=np.float64).reshape(-1, 3)
    if len(colors_rgb) == 0:
        return np.zeros(0, dtype=np.int64)
    lab = to_lab(colors_rgb)[:, None, :]  # (N, 1, 3)
    pal = np.array([p.lab if p.lab is not None else to_lab(np.array(p.rgb)) for p in palette])[None]
    de = deltaE_ciede2000(np.broadcast_to(lab, (lab.shape[0], pal.shape[1], 3)),
                          np.broadcast_to(pal, (lab.shape[0], pal.shape[1], 3)))
    return de.argmin(axis=1).astype(np.int64)


def swatch_image(palette: list[PaletteColor], size: int = 64) -> np.ndarray:
    """A strip of swatches, widths proportional to share (min 1/3 of a cell), uint8 RGB."""
    cells = [max(size // 3, int(round(p.share * size * len(palette)))) for p in palette]
    strip = np.zeros((size, sum(cells), 3), dtype=np.uint8)
    x = 0
    for p, w in zip(palette, cells, strict=True):
        strip[:, x : x + w] = np.round(np.array(p.rgb) * 255).astype(np.uint8)
        x += w
    return strip
