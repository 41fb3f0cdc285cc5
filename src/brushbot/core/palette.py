"""Palettes: k-means in CIE Lab (perceptual) and CIEDE2000 mapping of stroke colours.

A palette colour's ``share`` is the fraction of the picture it covers, i.e. how much of that
paint to mix. scikit-learn does the clustering and scikit-image the colour science.
"""

from __future__ import annotations

import numpy as np
from skimage.color import deltaE_ciede2000, lab2rgb, rgb2lab
from sklearn.cluster import KMeans

from brushbot.core.painting import PaletteColor

#: Pixels sampled for clustering; plenty for 10 colours and keeps k-means well under a second.
SAMPLE_PIXELS = 20_000


def to_lab(rgb: np.ndarray) -> np.ndarray:
    """sRGB in [0, 1] ``(..., 3)`` → CIE Lab (D65)."""
    rgb = np.clip(np.asarray(rgb, dtype=np.float64), 0.0, 1.0)
    return rgb2lab(rgb.reshape(-1, 1, 3)).reshape(rgb.shape)


def to_rgb(lab: np.ndarray) -> np.ndarray:
    lab = np.asarray(lab, dtype=np.float64)
    return np.clip(lab2rgb(lab.reshape(-1, 1, 3)).reshape(lab.shape), 0.0, 1.0)


def extract_palette(image: np.ndarray, k: int = 10, seed: int = 0) -> list[PaletteColor]:
    """The ``k`` paints that best cover ``image`` (RGB float ``(H, W, 3)``), most used first."""
    if k < 1:
        raise ValueError("a palette needs at least one colour")
    pixels = np.asarray(image, dtype=np.float64).reshape(-1, 3)
    rng = np.random.default_rng(seed)
    sample = pixels[rng.choice(len(pixels), SAMPLE_PIXELS, replace=False)] if len(pixels) > SAMPLE_PIXELS else pixels
    lab = to_lab(sample)
    k_eff = int(min(k, len(np.unique(np.round(lab, 1), axis=0))))
    km = KMeans(n_clusters=k_eff, n_init=4, random_state=seed).fit(lab)
    counts = np.bincount(km.labels_, minlength=k_eff).astype(np.float64)
    share = counts / counts.sum()
    order = np.argsort(-share, kind="stable")
    centres = km.cluster_centers_[order]
    rgb = to_rgb(centres)
    return [
        PaletteColor(rgb=tuple(float(v) for v in rgb[i]), share=float(share[order][i]),
                     lab=tuple(float(v) for v in centres[i]))
        for i in range(k_eff)
    ]


def palette_for_strokes(rgb: np.ndarray, area: np.ndarray, k: int = 10, seed: int = 0) -> list[PaletteColor]:
    """The ``k`` paints a plan needs: k-means in Lab over the strokes' own colours, each weighted by
    the area it paints; ``share`` is the fraction of painted area (how much of each paint to mix).

    Clustering the photo's pixels instead lets large areas take every paint: on the example
    portrait the face, a small part of the picture, got no skin tone and was painted grey.
    """
    rgb = np.asarray(rgb, dtype=np.float64).reshape(-1, 3)
    area = np.asarray(area, dtype=np.float64).reshape(-1)
    lab = to_lab(rgb)
    k_eff = int(min(k, len(np.unique(np.round(lab, 1), axis=0))))
    if k_eff < 1:
        return []
    km = KMeans(n_clusters=k_eff, n_init=4, random_state=seed).fit(lab, sample_weight=area + 1e-12)
    share = np.bincount(km.labels_, weights=area, minlength=k_eff)
    share = share / max(share.sum(), 1e-12)
    order = np.argsort(-share, kind="stable")
    centres = km.cluster_centers_[order]
    out_rgb = to_rgb(centres)
    return [PaletteColor(rgb=tuple(float(v) for v in out_rgb[i]), share=float(share[order][i]),
                         lab=tuple(float(v) for v in centres[i])) for i in range(k_eff)]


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
