"""Where a viewer looks: the content mask, and faces where the bundled detector finds them.

The VGG-16 content mask of a natural photo lights texture (grass, bark, water) about as much as
a person in it, so a small face would get no more of the finer brushes, and no more paints, than
the wall behind it. Faces found by MTCNN (the detector the evaluation uses, at the size it is
run there) are raised above everything else.
"""

from __future__ import annotations

import cv2
import numpy as np

from brushbot.objectives.losses import paint_weight

#: A face pixel's focus is 1 + this times what the content mask alone gives it. On the 16 pilot
#: photos with people (paint --arm plans, rendered): a face on 4 (mean p 0.30) with 4, on 2
#: (0.21) with 0, on 4 (but MSE 1.2 x) with 10.
FACE_GAIN = 4.0
#: Face boxes are grown by this share of their size on each side (hair line, chin, ears).
FACE_MARGIN = 0.15
#: The detector sees the photo at this size on its longer side and finds faces this small.
DETECT_PX = 400
MIN_FACE_PX = 20.0


def face_boxes(image: np.ndarray) -> np.ndarray:
    """Face boxes ``(F, 4)`` as ``x0, y0, x1, y1`` in pixels of ``image`` (RGB float)."""
    import torch

    from brushbot.perception.mtcnn import MTCNN, MTCNNConfig

    h, w = image.shape[:2]
    scale = DETECT_PX / max(h, w)
    small = cv2.resize(image.astype(np.float32), (max(1, round(w * scale)), max(1, round(h * scale))),
                       interpolation=cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR)
    detector = MTCNN(MTCNNConfig(image_size=DETECT_PX, min_face=MIN_FACE_PX))
    with torch.inference_mode():
        found = detector.detect(np.clip(small, 0, 1))[0]
    return np.asarray(found.boxes, dtype=np.float64).reshape(-1, 4) / (found.scale * scale)


def face_map(shape: tuple[int, int], boxes: np.ndarray) -> np.ndarray:
    """``(H, W)`` in [0, 1]: 1 inside each (grown) face box, feathered at its edge."""
    h, w = shape
    out = np.zeros((h, w), np.float32)
    for x0, y0, x1, y1 in boxes:
        mx, my = FACE_MARGIN * (x1 - x0), FACE_MARGIN * (y1 - y0)
        a, b = max(0, int(x0 - mx)), max(0, int(y0 - my))
        c, d = min(w, int(np.ceil(x1 + mx))), min(h, int(np.ceil(y1 + my)))
        out[b:d, a:c] = 1.0
    if out.any():
        k = max(3, int(0.02 * max(h, w)) | 1)
        out = np.maximum(out, cv2.GaussianBlur(out, (k, k), 0))
    return out


def focus_map(mask: np.ndarray, faces: np.ndarray | None = None) -> np.ndarray:
    """How much each pixel's error matters: the paint weight of the content ``mask`` (``(H, W)``),
    raised ``FACE_GAIN`` times over where ``faces`` (a :func:`face_map` of the same size) is 1."""
    weight = paint_weight(np.asarray(mask, dtype=np.float32))
    if faces is None:
        return weight
    return weight * (1.0 + FACE_GAIN * faces)

