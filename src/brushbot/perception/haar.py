"""OpenCV's Viola–Jones Haar cascade: a second, independent opinion on "is there a face?".

It gives no calibrated probability; ``face_probs`` reports 1.0 / 0.0 (found / not found) so it
plugs into the same curves as MTCNN. Same protocol: resized to 128 px on the longer side,
faces of at least 30 px. Two changes make it usable on tight portrait crops (measured on 300
faces/val and 300 natural/train photos): a replicated 25 % border, because a face filling the
frame leaves the cascade no window to fit (17 % → 42 % found), and the profile cascade (both
directions) after the frontal one, with 3 neighbours (→ 72 % found, 4 % of natural photos).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import cv2
import numpy as np
import torch

from brushbot.perception.weights_path import MissingWeightsError

FRONTAL = "haarcascade_frontalface_default.xml"
PROFILE = "haarcascade_profileface.xml"


@dataclass(frozen=True)
class HaarConfig:
    image_size: int = 128
    min_face: int = 30
    scale_factor: float = 1.1
    min_neighbors: int = 3  #: lower finds more faces and more false ones (OpenCV's default: 3)
    border: float = 0.25  #: replicated margin, as a fraction of the resized image's longer side
    profile: bool = True  #: also try the profile cascade (and its mirror image)


@lru_cache(maxsize=2)
def _cascade(name: str) -> cv2.CascadeClassifier:
    path = Path(cv2.data.haarcascades) / name
    clf = cv2.CascadeClassifier(str(path))
    if clf.empty():
        raise MissingWeightsError(f"OpenCV cascade {path} is missing (opencv-python-headless < 5 ships it)")
    return clf


def _gray_uint8(images: torch.Tensor | np.ndarray) -> list[np.ndarray]:
    if isinstance(images, torch.Tensor):
        arr = images.detach().float().clamp(0, 1).permute(0, 2, 3, 1).cpu().numpy()
    else:
        arr = images[None] if images.ndim == 3 else images
        arr = arr.astype(np.float32) / 255.0 if arr.dtype == np.uint8 else arr
    u8 = (np.clip(arr, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
    return [cv2.cvtColor(im, cv2.COLOR_RGB2GRAY) for im in u8]


class HaarFaceDetector:
    """Frontal-face Haar cascade over a batch (one OpenCV call per image; it is fast)."""

    def __init__(self, config: HaarConfig | None = None) -> None:
        self.config = config or HaarConfig()
        self.frontal = _cascade(FRONTAL)
        self.profile = _cascade(PROFILE) if self.config.profile else None

    def _find(self, gray: np.ndarray) -> np.ndarray:
        cfg = self.config
        args = dict(scaleFactor=cfg.scale_factor, minNeighbors=cfg.min_neighbors,
                    minSize=(cfg.min_face, cfg.min_face))
        found = np.asarray(self.frontal.detectMultiScale(gray, **args), dtype=np.float64).reshape(-1, 4)
        if len(found) == 0 and self.profile is not None:
            found = np.asarray(self.profile.detectMultiScale(gray, **args), dtype=np.float64).reshape(-1, 4)
            if len(found) == 0:
                mirrored = self.profile.detectMultiScale(cv2.flip(gray, 1), **args)
                found = np.asarray(mirrored, dtype=np.float64).reshape(-1, 4)
                found[:, 0] = gray.shape[1] - found[:, 0] - found[:, 2]
        return found

    def detect(self, images: torch.Tensor | np.ndarray) -> list[np.ndarray]:
        """Boxes ``(n, 4)`` as (x1, y1, x2, y2) in pixels of the input, per image."""
        cfg = self.config
        out = []
        for gray in _gray_uint8(images):
            h, w = gray.shape
            scale = cfg.image_size / max(h, w)
            small = cv2.resize(gray, (max(1, round(w * scale)), max(1, round(h * scale))),
                               interpolation=cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR)
            pad = round(cfg.border * max(small.shape))
            if pad:
                small = cv2.copyMakeBorder(small, pad, pad, pad, pad, cv2.BORDER_REPLICATE)
            xywh = self._find(small)
            xyxy = np.concatenate([xywh[:, :2], xywh[:, :2] + xywh[:, 2:]], axis=1) - pad
            out.append(xyxy / scale)
        return out

    def face_probs(self, images: torch.Tensor | np.ndarray) -> np.ndarray:
        return np.array([1.0 if len(b) else 0.0 for b in self.detect(images)])
