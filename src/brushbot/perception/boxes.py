"""Box arithmetic for the MTCNN cascade: NMS, squaring, regression, batched crops.

Boxes are ``(x1, y1, x2, y2)`` in continuous pixel coordinates (pixel ``i`` spans ``[i, i+1)``).
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F


def nms(boxes: np.ndarray, scores: np.ndarray, groups: np.ndarray, threshold: float,
        method: str = "union") -> np.ndarray:
    """Greedy non-maximum suppression within each group; indices of the kept boxes.

    ``method="union"`` suppresses by IoU, ``"min"`` by intersection over the smaller box (MTCNN's
    last stage, which removes a small box inside a bigger one).
    """
    if len(boxes) == 0:
        return np.zeros(0, dtype=np.int64)
    area = np.clip(boxes[:, 2] - boxes[:, 0], 0, None) * np.clip(boxes[:, 3] - boxes[:, 1], 0, None)
    order = np.lexsort((-scores, groups))
    keep: list[int] = []
    starts = np.flatnonzero(np.r_[True, np.diff(groups[order]) != 0])
    for lo, hi in zip(starts, np.r_[starts[1:], len(order)], strict=True):
        idx = order[lo:hi]
        while len(idx):
            i, rest = idx[0], idx[1:]
            keep.append(int(i))
            w = np.minimum(boxes[i, 2], boxes[rest, 2]) - np.maximum(boxes[i, 0], boxes[rest, 0])
            h = np.minimum(boxes[i, 3], boxes[rest, 3]) - np.maximum(boxes[i, 1], boxes[rest, 1])
            inter = np.clip(w, 0, None) * np.clip(h, 0, None)
            if method == "min":
                denom = np.minimum(area[i], area[rest])
            else:
                denom = area[i] + area[rest] - inter
            idx = rest[inter <= threshold * np.maximum(denom, 1e-12)]
    return np.asarray(keep, dtype=np.int64)


def regress(boxes: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Apply MTCNN's box offsets (fractions of the box width/height per edge)."""
    wh = np.stack([boxes[:, 2] - boxes[:, 0], boxes[:, 3] - boxes[:, 1]], axis=1)
    return boxes + offsets * np.tile(wh, 2)


def square(boxes: np.ndarray) -> np.ndarray:
    """Grow each box to a square around its centre (the nets see square crops)."""
    c = (boxes[:, :2] + boxes[:, 2:]) / 2.0
    side = np.max(boxes[:, 2:] - boxes[:, :2], axis=1, keepdims=True)
    return np.concatenate([c - side / 2.0, c + side / 2.0], axis=1)


def crops(images: torch.Tensor, boxes: np.ndarray, image_index: np.ndarray, size: int,
          clip: bool = True) -> torch.Tensor:
    """Exact area-resampled ``size``² crops of ``images`` (B, 3, H, W) at (fractional) ``boxes``.

    ``clip=True`` first cuts each box to the image and stretches what is left to the square (what
    facenet-pytorch does, and so the paper's evaluation); ``clip=False`` keeps the box and treats
    the image as zero outside (the original MTCNN code).

    Every output pixel is the mean of the image over its cell. The integral of a piecewise-
    constant image is bilinear inside each pixel, so bilinear lookups in the summed-area table
    give cell integrals exactly: one ``grid_sample`` per image for all its boxes, ``(size+1)²``
    lookups per box, whatever the box size.
    """
    n = len(boxes)
    if n == 0:
        return images.new_zeros((0, 3, size, size))
    h, w = images.shape[-2:]
    if clip:
        boxes = np.clip(boxes, 0.0, [w, h, w, h])
    sat = F.pad(images.double().cumsum(-1).cumsum(-2), (1, 0, 1, 0))  # (B, 3, H+1, W+1)
    t = np.linspace(0.0, 1.0, size + 1)
    xs = boxes[:, 0:1] + t[None] * (boxes[:, 2:3] - boxes[:, 0:1])  # (n, size+1) cell edges
    ys = boxes[:, 1:2] + t[None] * (boxes[:, 3:4] - boxes[:, 1:2])
    gx = np.broadcast_to((2.0 * xs / w - 1.0)[:, None, :], (n, size + 1, size + 1))
    gy = np.broadcast_to((2.0 * ys / h - 1.0)[:, :, None], (n, size + 1, size + 1))
    grid = torch.from_numpy(np.stack([gx, gy], axis=-1)).to(images.device)  # (n, s+1, s+1, 2)
    integral = torch.empty((n, 3, size + 1, size + 1), dtype=torch.float64, device=images.device)
    for i in np.unique(image_index):
        sel = np.flatnonzero(image_index == i)
        g = grid[sel].reshape(1, len(sel) * (size + 1), size + 1, 2)
        # border padding = the integral stays constant beyond the image, i.e. zeros outside.
        v = F.grid_sample(sat[int(i) : int(i) + 1], g, mode="bilinear", padding_mode="border",
                          align_corners=True)
        integral[torch.as_tensor(sel)] = v.view(3, len(sel), size + 1, size + 1).transpose(0, 1)
    sums = integral[..., 1:, 1:] - integral[..., :-1, 1:] - integral[..., 1:, :-1] + integral[..., :-1, :-1]
    area = np.diff(xs, axis=1)[:, None, :] * np.diff(ys, axis=1)[:, :, None]  # (n, s, s)
    area_t = torch.from_numpy(np.maximum(area, 1e-12)).to(images.device)[:, None]
    return (sums / area_t).to(images.dtype)
