"""Seeing a content mask: a heat map laid over the photo, and the mask as a reusable grey image."""

from __future__ import annotations

import cv2
import numpy as np

#: Longest side of the overlay image; enough to judge a mask, small enough to write quickly.
MAX_VIEW_SIDE = 1024


def mask_size(photo_hw: tuple[int, int], width_px: int) -> tuple[int, int]:
    """(H, W) of a canvas ``width_px`` wide with the photo's aspect ratio."""
    h, w = photo_hw
    return max(1, round(h * width_px / w)), int(width_px)


def overlay(photo: np.ndarray, mask: np.ndarray, strength: float = 0.6) -> np.ndarray:
    """The photo (float RGB [0, 1]) dimmed, with the mask as an inferno heat map over it (uint8 RGB)."""
    h, w = photo.shape[:2]
    scale = min(1.0, MAX_VIEW_SIDE / max(h, w))
    vh, vw = max(1, round(h * scale)), max(1, round(w * scale))
    base = cv2.resize(photo.astype(np.float32), (vw, vh), interpolation=cv2.INTER_AREA if scale < 1 else
                      cv2.INTER_LINEAR)
    m = cv2.resize(mask.astype(np.float32), (vw, vh), interpolation=cv2.INTER_LINEAR)
    heat_bgr = cv2.applyColorMap((np.clip(m, 0, 1) * 255).astype(np.uint8), cv2.COLORMAP_INFERNO)
    heat = heat_bgr[..., ::-1].astype(np.float32) / 255.0
    grey = base.mean(axis=2, keepdims=True)
    out = (1.0 - strength) * grey + strength * heat
    return (np.clip(out, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


def colour_bar(height: int, width: int = 64) -> np.ndarray:
    """A vertical legend of the heat map: weight 1 at the top, 0 at the bottom, labelled (uint8 RGB)."""
    bar_w, pad = max(8, width // 4), max(4, height // 32)
    ramp = np.linspace(255, 0, height - 2 * pad).astype(np.uint8)[:, None]
    heat = cv2.applyColorMap(np.repeat(ramp, bar_w, axis=1), cv2.COLORMAP_INFERNO)[..., ::-1]
    out = np.full((height, width, 3), 255, np.uint8)
    out[pad : height - pad, pad : pad + bar_w] = heat
    scale = max(0.3, height / 700)
    for text, y in (("1", pad + int(14 * scale * 2)), ("0.5", height // 2), ("0", height - pad)):
        cv2.putText(out, text, (pad + bar_w + 3, y), cv2.FONT_HERSHEY_SIMPLEX, scale, (0, 0, 0), 1, cv2.LINE_AA)
    return out


def mask_sheet(photo: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """What ``brushbot mask`` writes: the photo, the mask over it as a heat map, and the legend,
    side by side (uint8 RGB)."""
    view = overlay(photo, mask)
    h, w = view.shape[:2]
    left = cv2.resize(photo.astype(np.float32), (w, h), interpolation=cv2.INTER_AREA)
    left = (np.clip(left, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
    gap = np.full((h, max(4, w // 64), 3), 255, np.uint8)
    return np.concatenate([left, gap, view, gap, colour_bar(h, max(48, w // 8))], axis=1)


def mask_to_uint8(mask: np.ndarray) -> np.ndarray:
    """The mask as an 8-bit grey image (white = important), readable back by ``load_mask_image``."""
    return (np.clip(mask, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
