"""Palettes: the paints chosen from a photo (k-means) and CIEDE2000 mapping of colours to them.

A palette colour's ``share`` is the part of the paint laid that it is, i.e. how much of that
paint to mix. OpenCV does the clustering (``cv2.kmeans``, k-means++ seeding, best of 2 runs);
numpy the colour science: sRGB ↔ CIE Lab (D65) here, with scikit-image's constants, and CIEDE2000
in ``color_difference``. Both libraries cost more to import than the work: scikit-learn's KMeans
(same Lab inertia within 0.1 % on the examples, lower in two cases) ~0.9 s of every ``brushbot
paint``, ``skimage.color`` (it loads ``scipy.linalg``) ~0.25 s, of a 5-s budget. OpenCV's own Lab
was measured and not taken: its float sRGB curve (a 1024-entry table) is off scikit-image's by up
to 0.6 in a* on dark colours, and even fed exact linear RGB its white point (0.950456, 1.088754)
moves Lab by up to 0.005 and changes 48 of 100,000 ``nearest`` choices (by up to 2.9 ΔE00, as
CIEDE2000's hue terms jump near grey). These functions match scikit-image to 3e-13.
"""

from __future__ import annotations

import cv2
import numpy as np

from brushbot.core.color_difference import delta_e_ciede2000
from brushbot.core.painting import PaletteColor

#: Pixels sampled for clustering, and k-means restarts (the most compact one is kept) with the
#: iteration limit of each. 8,000 pixels and 2 runs choose the example's 10 paints in 0.10 s
#: against 0.50 s for 20,000 and 4; the default 512-px paints of the two examples and BSDS 100075,
#: 100080 end at MSE 0.00536 / 0.00485 / 0.00365 / 0.00131 against 0.00534 / 0.00501 / 0.00365 /
#: 0.00130.
SAMPLE_PIXELS = 8_000
ATTEMPTS, MAX_ITER = 2, 300

#: sRGB primaries → CIE XYZ, the D65 white (2° observer) and the CIE Lab constants, as
#: scikit-image has them (see the module docstring for why not OpenCV's).
_XYZ_FROM_RGB = np.array([[0.412453, 0.357580, 0.180423],
                          [0.212671, 0.715160, 0.072169],
                          [0.019334, 0.119193, 0.950227]])
_RGB_FROM_XYZ = np.linalg.inv(_XYZ_FROM_RGB)
_WHITE = np.array([0.95047, 1.0, 1.08883])
_EPSILON, _KAPPA, _F_EPSILON = 0.008856, 7.787, 0.2068966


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


def srgb_to_linear(srgb: np.ndarray) -> np.ndarray:
    """The sRGB transfer function undone (IEC 61966-2-1)."""
    srgb = np.asarray(srgb, dtype=np.float64)
    return np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(lin: np.ndarray) -> np.ndarray:
    """Linear RGB → sRGB, clipped to [0, 1]."""
    lin = np.clip(np.asarray(lin, dtype=np.float64), 0.0, 1.0)
    return np.clip(np.where(lin <= 0.0031308, lin * 12.92, 1.055 * lin ** (1 / 2.4) - 0.055), 0.0, 1.0)


def to_lab(rgb: np.ndarray) -> np.ndarray:
    """sRGB in [0, 1] ``(..., 3)`` → CIE Lab (D65), float64."""
    xyz = srgb_to_linear(np.clip(np.asarray(rgb, dtype=np.float64), 0.0, 1.0)) @ _XYZ_FROM_RGB.T / _WHITE
    f = np.where(xyz > _EPSILON, np.cbrt(xyz), _KAPPA * xyz + 16.0 / 116.0)
    fx, fy, fz = f[..., 0], f[..., 1], f[..., 2]
    return np.stack([116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)], axis=-1)


def to_rgb(lab: np.ndarray) -> np.ndarray:
    """CIE Lab (D65) ``(..., 3)`` → sRGB in [0, 1], float64 (out-of-gamut colours clipped)."""
    lab = np.asarray(lab, dtype=np.float64)
    fy = (lab[..., 0] + 16.0) / 116.0
    f = np.stack([fy + lab[..., 1] / 500.0, fy, np.maximum(fy - lab[..., 2] / 200.0, 0.0)], axis=-1)
    xyz = np.where(f > _F_EPSILON, f**3, (f - 16.0 / 116.0) / _KAPPA) * _WHITE
    return linear_to_srgb(xyz @ _RGB_FROM_XYZ.T)


def photo_paints(image: np.ndarray, k: int = 10, seed: int = 0,
                 focus: np.ndarray | None = None) -> list[PaletteColor]:
    """The ``k`` paints to plan with, chosen from the photo before any stroke: k-means in RGB
    (the space the planners' loss is measured in) over the pixels, each weighted by its gradient
    magnitude plus the mean one, so that small detailed parts (a face, an eye) get paints of their
    own rather than the large flat areas taking them all; ``share`` is the weight each covers.

    Measured on the example portrait (128 px, 200 strokes, search planner, every stroke planned in
    these paints): MSE 1.157x the continuous-colour plan's, against 1.164x for unweighted RGB
    k-means, 1.199x for k-means in Lab and 1.395x for snapping a continuous plan's colours to
    k-means of its strokes afterwards. ``focus`` ``(H, W)`` multiplies each pixel's weight
    (``planners/focus.py``).
    """
    if k < 1:
        raise ValueError("a palette needs at least one colour")
    img = np.asarray(image, dtype=np.float32)
    grey = img.mean(-1)
    grad = np.sqrt(cv2.Sobel(grey, cv2.CV_32F, 1, 0) ** 2 + cv2.Sobel(grey, cv2.CV_32F, 0, 1) ** 2).reshape(-1)
    weight = grad + grad.mean() + 1e-6
    if focus is not None:  # where a viewer looks gets paints of its own (a face its skin tones)
        weight = weight * cv2.resize(np.asarray(focus, np.float32), (img.shape[1], img.shape[0]),
                                     interpolation=cv2.INTER_AREA).reshape(-1)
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
    de = delta_e_ciede2000(lab, pal)  # (N, K)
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
