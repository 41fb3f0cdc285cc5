"""MTCNN face detection (Zhang et al. 2016) for batches of images: P-Net → R-Net → O-Net.

The evaluation protocol of the paper: images at 128², faces of at least 30 px, and a face counts
when its probability exceeds 0.5. An image's *face probability* here is the highest O-Net score of
any candidate that survived P-Net and R-Net (0 when none did), so "detected" is simply
``face_prob > threshold`` and the score also gives smooth curves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import torch
import torch.nn.functional as F

from brushbot.perception.boxes import crops, nms, regress, square
from brushbot.perception.mtcnn_nets import load_mtcnn_nets


@dataclass(frozen=True)
class MTCNNConfig:
    """Cascade settings; the defaults are the paper's protocol and MTCNN's usual stage thresholds."""

    image_size: int = 128  #: images are resized so their longer side is this (the paper: 128²)
    min_face: float = 30.0  #: smallest face, in pixels of the resized image
    threshold: float = 0.5  #: O-Net probability above which a face counts
    pnet_threshold: float = 0.6
    rnet_threshold: float = 0.7
    factor: float = 0.709  #: pyramid scale step
    nms_pnet_scale: float = 0.5  #: within one scale of one image
    nms_pnet: float = 0.7
    nms_rnet: float = 0.7
    nms_onet: float = 0.7  #: "min" overlap
    max_batch: int = 256  #: images per chunk, bounding memory
    #: Boxes reaching past the image edge: cut them to the image and stretch (facenet-pytorch, the
    #: paper's detector) rather than zero-pad (original MTCNN). Tight face crops need this: measured
    #: on faces/val at p > 0.5, 87.8 % detected with zero padding.
    clip_crops: bool = True


@dataclass
class FaceResult:
    """One image's detections, in pixels of the resized image (``scale`` maps back to the input)."""

    prob: float  #: highest O-Net score (0.0 when no candidate reached O-Net)
    boxes: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))  #: faces above threshold
    scores: np.ndarray = field(default_factory=lambda: np.zeros(0))
    landmarks: np.ndarray = field(default_factory=lambda: np.zeros((0, 5, 2)))  #: eyes, nose, mouth
    scale: float = 1.0  #: resized / input size


def _as_batch(images: torch.Tensor | np.ndarray) -> torch.Tensor:
    """(B, 3, H, W) RGB [0, 1] tensor, or (H, W, 3) / (B, H, W, 3) arrays (float [0, 1] or uint8)."""
    if isinstance(images, np.ndarray):
        arr = images.astype(np.float32) / 255.0 if images.dtype == np.uint8 else images.astype(np.float32)
        arr = arr[None] if arr.ndim == 3 else arr
        return torch.from_numpy(np.ascontiguousarray(arr)).permute(0, 3, 1, 2)
    return images.float()


class MTCNN:
    """The cascade over a batch: every stage runs once over all candidates of all images."""

    def __init__(self, config: MTCNNConfig | None = None, device: str = "cpu") -> None:
        self.config = config or MTCNNConfig()
        self.device = device
        self.pnet, self.rnet, self.onet = load_mtcnn_nets(device)

    def _resize(self, images: torch.Tensor) -> tuple[torch.Tensor, float]:
        h, w = images.shape[-2:]
        scale = self.config.image_size / max(h, w)
        if scale != 1.0:
            size = (max(1, round(h * scale)), max(1, round(w * scale)))
            images = F.interpolate(images, size=size, mode="bilinear", align_corners=False,
                                   antialias=scale < 1.0)
        return images.clamp(0.0, 1.0) * 255.0, scale

    def _pyramid(self, h: int, w: int) -> list[float]:
        m = 12.0 / self.config.min_face
        scales, side = [], min(h, w) * m
        while side >= 12.0:
            scales.append(m)
            m *= self.config.factor
            side *= self.config.factor
        return scales

    def _stage1(self, x: torch.Tensor) -> tuple[np.ndarray, np.ndarray]:
        """P-Net over the pyramid: candidate boxes (n, 4) and their image indices."""
        cfg = self.config
        h, w = x.shape[-2:]
        cells, offsets, scores, images, groups = [], [], [], [], []
        scales = self._pyramid(h, w)
        for si, s in enumerate(scales):
            hs, ws = math.ceil(h * s), math.ceil(w * s)
            scaled = F.interpolate(x, size=(hs, ws), mode="area")
            prob, reg = self.pnet((scaled - 127.5) / 128.0)
            b, yy, xx = torch.nonzero(prob >= cfg.pnet_threshold, as_tuple=True)
            if len(b) == 0:
                continue
            sx, sy = ws / w, hs / h  # the 12-px window of cell (y, x) starts at (2x, 2y) when scaled
            x0, y0 = xx.double() * 2.0, yy.double() * 2.0
            cells.append(torch.stack([x0 / sx, y0 / sy, (x0 + 12.0) / sx, (y0 + 12.0) / sy], 1).numpy())
            offsets.append(reg[b, :, yy, xx].double().numpy())
            scores.append(prob[b, yy, xx].numpy())
            images.append(b.numpy())
            groups.append(b.numpy() * len(scales) + si)  # one NMS group per image and scale
        if not cells:
            return np.zeros((0, 4)), np.zeros(0, dtype=np.int64)
        box, off, score = np.concatenate(cells), np.concatenate(offsets), np.concatenate(scores)
        img, group = np.concatenate(images), np.concatenate(groups)
        # As in MTCNN: suppress the raw windows within each scale, then across scales, then regress.
        keep = nms(box, score, group, cfg.nms_pnet_scale)
        keep = keep[nms(box[keep], score[keep], img[keep], cfg.nms_pnet)]
        return square(regress(box[keep], off[keep])), img[keep]

    def _stage2(self, x: torch.Tensor, boxes: np.ndarray, img: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if len(boxes) == 0:
            return boxes, img
        prob, reg = self.rnet((crops(x, boxes, img, 24, self.config.clip_crops) - 127.5) / 128.0)
        ok = (prob > self.config.rnet_threshold).numpy()
        boxes, img, scores, reg = boxes[ok], img[ok], prob.numpy()[ok], reg.numpy()[ok]
        keep = nms(boxes, scores, img, self.config.nms_rnet)
        return square(regress(boxes[keep], reg[keep])), img[keep]

    @torch.no_grad()
    def detect(self, images: torch.Tensor | np.ndarray) -> list[FaceResult]:
        """Faces in each image of a batch (all images of one batch share a size)."""
        batch = _as_batch(images).to(self.device)
        out: list[FaceResult] = []
        for lo in range(0, len(batch), self.config.max_batch):
            out.extend(self._detect_chunk(batch[lo : lo + self.config.max_batch]))
        return out

    def _detect_chunk(self, batch: torch.Tensor) -> list[FaceResult]:
        cfg = self.config
        x, scale = self._resize(batch)
        boxes, img = self._stage2(x, *self._stage1(x))
        results = [FaceResult(prob=0.0, scale=scale) for _ in range(len(batch))]
        if len(boxes) == 0:
            return results
        prob_t, reg_t, marks_t = self.onet((crops(x, boxes, img, 48, self.config.clip_crops) - 127.5) / 128.0)
        prob, reg, marks = prob_t.numpy(), reg_t.numpy(), marks_t.numpy()
        best = np.zeros(len(batch))
        np.maximum.at(best, img, prob)
        ok = prob > cfg.threshold
        wh = (boxes[:, 2:] - boxes[:, :2])[:, None, :]
        points = boxes[:, None, :2] + np.stack([marks[:, :5], marks[:, 5:]], axis=-1) * wh
        final = regress(boxes, reg)
        keep = np.flatnonzero(ok)[nms(final[ok], prob[ok], img[ok], cfg.nms_onet, method="min")]
        for i, r in enumerate(results):
            r.prob = float(best[i])
            sel = keep[img[keep] == i]
            r.boxes, r.scores, r.landmarks = final[sel], prob[sel], points[sel]
        return results

    def face_probs(self, images: torch.Tensor | np.ndarray) -> np.ndarray:
        """Each image's face probability ``(B,)``; a face counts where it exceeds the threshold."""
        return np.array([r.prob for r in self.detect(images)], dtype=np.float64)
