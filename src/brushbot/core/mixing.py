"""How to mix a paint from a few tubes: the closest recipe of up to three base paints.

Paint mixes subtractively (blue and yellow make green, not grey). ColorAide (a maintained colour
library, MIT) implements spectral.js's Kubelka–Munk model: an sRGB colour becomes a reflectance
curve over 38 wavelengths, each curve's K/S = (1 − R)² / 2R is mixed in proportion to the
concentrations (parts² × luminance, the tinting strength), and the curve goes back to colour
through the CIE observer. Its pairwise ``mix`` is pure Python (0.6 ms a mix), so the same model is
evaluated here on ColorAide's own curves with numpy, for every recipe (1–3 tubes, 1–16 parts each)
at once, and scored by CIEDE2000 (checked against ColorAide's ``mix`` in the tests). A hint, not a
colourimeter: real tubes differ by brand. (pymixbox models pigments better but is licensed for
non-commercial use only.)
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass

import numpy as np
from coloraide.interpolate import spectral as _spectral
from coloraide.spaces.srgb_linear import XYZ_TO_RGB

from brushbot.core.color_difference import delta_e_ciede2000
from brushbot.core.palette import linear_to_srgb, srgb_to_linear, to_lab

#: A common limited palette: tube name → masstone sRGB (approximate).
BASE_PAINTS: dict[str, tuple[float, float, float]] = {
    "titanium white": (0.96, 0.96, 0.95),
    "ivory black": (0.10, 0.10, 0.10),
    "cadmium yellow": (1.00, 0.82, 0.02),
    "yellow ochre": (0.80, 0.62, 0.20),
    "cadmium red": (0.89, 0.10, 0.13),
    "burnt umber": (0.38, 0.22, 0.14),
    "ultramarine blue": (0.07, 0.06, 0.56),
    "phthalo green": (0.02, 0.35, 0.25),
}
#: Parts a tube may have in a recipe (white often outweighs a dark tube many times).
PARTS = (1, 2, 3, 4, 6, 8, 12, 16)


@dataclass(frozen=True)
class Recipe:
    parts: tuple[tuple[str, int], ...]
    rgb: tuple[float, float, float]
    delta_e: float

    def __str__(self) -> str:
        return " + ".join(f"{n} {name}" for name, n in self.parts)


#: ColorAide's reflectance curves of linear red, green, blue ``(3, 38)`` and CIE observer ``(38, 3)``.
_CURVES = np.array(_spectral.REFLECTANCE, dtype=np.float64)
_OBSERVER = np.array([_spectral.X_BAR, _spectral.Y_BAR, _spectral.Z_BAR], dtype=np.float64).T
_TO_RGB = np.array(XYZ_TO_RGB, dtype=np.float64)


def _recipes(n_base: int) -> tuple[np.ndarray, list[tuple[tuple[int, int], ...]]]:
    """Every recipe as a row of parts per base paint ``(R, n_base)``, and its (index, parts) list."""
    rows, items = [], []
    for size in (1, 2, 3):
        for combo in itertools.combinations(range(n_base), size):
            for parts in itertools.product(PARTS, repeat=size):
                if size > 1 and np.gcd.reduce(parts) > 1:
                    continue  # 2 + 2 is 1 + 1
                if size == 1 and parts[0] > 1:
                    continue
                row = np.zeros(n_base)
                row[list(combo)] = parts
                rows.append(row)
                items.append(tuple(zip(combo, parts, strict=True)))
    return np.array(rows), items


def mix(parts: np.ndarray, base_rgb: np.ndarray) -> np.ndarray:
    """sRGB of mixtures ``(R, 3)``: ``parts`` ``(R, B)`` of the base paints ``(B, 3)`` (sRGB)."""
    lin = np.clip(srgb_to_linear(base_rgb), 0.0, 1.0)
    refl = np.clip(lin @ _CURVES, _spectral.EPSILON, 1.0)  # (B, 38)
    lum = np.maximum((refl @ _OBSERVER)[:, 1], _spectral.EPSILON)  # tinting strength
    ks = (1.0 - refl) ** 2 / (2.0 * refl)
    conc = parts.astype(np.float64) ** 2 * lum
    conc = conc / conc.sum(1, keepdims=True)
    m = conc @ ks  # (R, 38)
    r = 1.0 + m - np.sqrt(m * m + 2.0 * m)
    return linear_to_srgb((r @ _OBSERVER) @ _TO_RGB.T)


@functools.lru_cache(maxsize=4)
def _mixtures(base: tuple[tuple[str, tuple[float, float, float]], ...]):
    """Every recipe of these base paints, its colour and its Lab (built once)."""
    rows, items = _recipes(len(base))
    mixed = mix(rows, np.array([rgb for _, rgb in base]))
    return items, mixed, to_lab(mixed)


def mixing_hints(colours: np.ndarray, base: dict[str, tuple[float, float, float]] | None = None) -> list[Recipe]:
    """The closest recipe for each colour ``(N, 3)`` (sRGB in [0, 1])."""
    base = base or BASE_PAINTS
    names = list(base)
    items, mixed, mixed_lab = _mixtures(tuple(base.items()))
    out = []
    for c in np.asarray(colours, dtype=np.float64).reshape(-1, 3):
        lab = to_lab(c)
        near = np.argsort(((mixed_lab - lab) ** 2).sum(-1))[:64]  # ΔE76 shortlist, then CIEDE2000
        de = delta_e_ciede2000(lab, mixed_lab[near])
        i = int(near[int(np.argmin(de))])
        de = {i: float(de.min())}
        out.append(Recipe(tuple((names[b], int(n)) for b, n in items[i]), tuple(float(v) for v in mixed[i]),
                          de[i]))
    return out
