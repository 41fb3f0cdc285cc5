"""CIEDE2000 colour difference, vectorised over any leading shape.

Written out in numpy rather than taken from scikit-image: ``skimage.color`` pulls in
``scipy.linalg`` and cost ~0.25 s of every ``brushbot paint`` for this formula and two colour
conversions. It follows G. Sharma, W. Wu and E. N. Dalal (2005), "The CIEDE2000 color-difference
formula: implementation notes, supplementary test data, and mathematical observations", Color
Res. Appl. 30(1), 21–30 (its steps in order below); the tests check it against the
paper's 34 test pairs and against ``skimage.color.deltaE_ciede2000`` on random pairs.
"""

from __future__ import annotations

import numpy as np

_25_POW_7 = 25.0**7


def delta_e_ciede2000(lab1: np.ndarray, lab2: np.ndarray, k_l: float = 1.0, k_c: float = 1.0,
                      k_h: float = 1.0) -> np.ndarray:
    """ΔE00 between CIE Lab colours ``(..., 3)`` (broadcast against each other), float64 ``(...)``."""
    lab1 = np.asarray(lab1, dtype=np.float64)
    lab2 = np.asarray(lab2, dtype=np.float64)
    l1, a1, b1 = lab1[..., 0], lab1[..., 1], lab1[..., 2]
    l2, a2, b2 = lab2[..., 0], lab2[..., 1], lab2[..., 2]

    # Step 1: a stretched by G so that neutral colours' hue differences weigh less; C', h'.
    c_bar7 = (0.5 * (np.hypot(a1, b1) + np.hypot(a2, b2))) ** 7
    g = 0.5 * (1.0 - np.sqrt(c_bar7 / (c_bar7 + _25_POW_7)))
    c1, h1 = _chroma_hue((1.0 + g) * a1, b1)
    c2, h2 = _chroma_hue((1.0 + g) * a2, b2)

    # Step 2: differences; the hue one takes the short way round and is 0 for a neutral colour.
    cc = c1 * c2
    h_diff = h2 - h1
    dh = np.where(h_diff > 180.0, h_diff - 360.0, np.where(h_diff < -180.0, h_diff + 360.0, h_diff))
    dh = np.where(cc == 0.0, 0.0, dh)
    d_l = l2 - l1
    d_c = c2 - c1
    d_h = 2.0 * np.sqrt(cc) * np.sin(np.radians(dh) / 2.0)

    # Step 3: means; the mean hue also goes the short way round, and is the sum for a neutral.
    l_bar = 0.5 * (l1 + l2)
    c_bar = 0.5 * (c1 + c2)
    h_sum = h1 + h2
    wrap = np.where(np.abs(h_diff) > 180.0, np.where(h_sum < 360.0, 360.0, -360.0), 0.0)
    h_bar = np.where(cc == 0.0, h_sum, 0.5 * (h_sum + wrap))

    # Step 3 (cont.): weights and the rotation term that tilts ellipses in the blue region.
    t = (1.0 - 0.17 * np.cos(np.radians(h_bar - 30.0)) + 0.24 * np.cos(np.radians(2.0 * h_bar))
         + 0.32 * np.cos(np.radians(3.0 * h_bar + 6.0)) - 0.20 * np.cos(np.radians(4.0 * h_bar - 63.0)))
    d_theta = 30.0 * np.exp(-(((h_bar - 275.0) / 25.0) ** 2))
    c_bar7 = c_bar**7
    r_c = 2.0 * np.sqrt(c_bar7 / (c_bar7 + _25_POW_7))
    s_l = 1.0 + 0.015 * (l_bar - 50.0) ** 2 / np.sqrt(20.0 + (l_bar - 50.0) ** 2)
    s_c = 1.0 + 0.045 * c_bar
    s_h = 1.0 + 0.015 * c_bar * t
    r_t = -np.sin(np.radians(2.0 * d_theta)) * r_c

    term_l = d_l / (k_l * s_l)
    term_c = d_c / (k_c * s_c)
    term_h = d_h / (k_h * s_h)
    return np.sqrt(np.maximum(term_l**2 + term_c**2 + term_h**2 + r_t * term_c * term_h, 0.0))


def _chroma_hue(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """C' and h' in degrees [0, 360); h' is 0 where a' = b = 0, as the paper sets it."""
    c = np.hypot(a, b)
    h = np.degrees(np.arctan2(b, a)) % 360.0
    return c, np.where(c == 0.0, 0.0, h)
