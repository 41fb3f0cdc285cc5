"""Does the content mask look at what makes a face a face? Focus and border, per mask variant.

    python benchmarks/bench_mask_focus.py --faces ../shared/data/faces/val --images 1000
    python benchmarks/bench_mask_focus.py ... --hed old/vgg16_l17.pt   # also HED's edge-tuned VGG-16

On each 128² face where MTCNN (p > 0.5) finds a face:
- focus = mean mask on the facial-feature discs (radius 6 px around the 5 landmarks) ÷ mean mask on
  the rest of the face box (target ≥ 1.15);
- border = mean mask on the outer 8-px frame ÷ mean mask on the interior (the zero-padding artefact
  lights the frame; tight face crops have background there, so lower is better).
Prints mean and bootstrap 95 % interval over images, and n.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from brushbot.core.image_folder import list_images
from brushbot.evaluate.images import load_targets
from brushbot.perception.content_mask import WORK_SHORT_SIDE, feature_mean, masks_from_features
from brushbot.perception.mtcnn import MTCNN

DISC_RADIUS = 6
FRAME = 8


def bootstrap(values: np.ndarray, reps: int = 2000, seed: int = 0) -> tuple[float, float]:
    rng = np.random.default_rng(seed)
    means = rng.choice(values, (reps, len(values))).mean(axis=1)
    return float(np.percentile(means, 2.5)), float(np.percentile(means, 97.5))


def focus_and_border(mask: np.ndarray, box: np.ndarray, marks: np.ndarray) -> tuple[float, float]:
    h, w = mask.shape
    yy, xx = np.mgrid[:h, :w]
    discs = np.zeros((h, w), bool)
    for x, y in marks:
        discs |= (xx - x) ** 2 + (yy - y) ** 2 <= DISC_RADIUS**2
    x0, y0, x1, y1 = np.clip(box, 0, [w, h, w, h]).round().astype(int)
    in_box = np.zeros((h, w), bool)
    in_box[y0:y1, x0:x1] = True
    frame = np.ones((h, w), bool)
    frame[FRAME:-FRAME, FRAME:-FRAME] = False
    focus = mask[discs & in_box].mean() / max(mask[in_box & ~discs].mean(), 1e-9)
    border = mask[frame].mean() / max(mask[~frame].mean(), 1e-9)
    return float(focus), float(border)


def hed_variant(path: Path) -> Callable[[torch.Tensor], torch.Tensor]:
    """HED's VGG-16 (Caffe input: BGR 0–255 minus its mean), zero-padded as it was shipped."""
    from brushbot.perception.vgg import VGG16Layer17

    net = VGG16Layer17()
    net.load_state_dict(torch.load(path, map_location="cpu", weights_only=True))
    net.eval().requires_grad_(False)
    mean_bgr = torch.tensor((104.00699, 116.66877, 122.67892)).view(1, 3, 1, 1)
    net.preprocess = lambda rgb: rgb.flip(1) * 255.0 - mean_bgr  # type: ignore[method-assign]

    def run(x: torch.Tensor) -> torch.Tensor:
        up = torch.nn.functional.interpolate(x, size=(WORK_SHORT_SIDE, WORK_SHORT_SIDE), mode="bilinear",
                                             align_corners=False)
        with torch.no_grad():
            return net(up).mean(dim=1, keepdim=True)

    return run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--faces", type=Path, required=True)
    ap.add_argument("--images", type=int, default=200)
    ap.add_argument("--hed", type=Path, default=None, help="HED VGG-16 state dict, for comparison")
    args = ap.parse_args()
    targets = load_targets(list_images(args.faces, args.images), 128)
    faces = MTCNN().detect(targets)
    variants: dict[str, Callable[[torch.Tensor], torch.Tensor]] = {
        f"ImageNet, reflect pad {p}": (lambda x, p=p: feature_mean(x, "float32", pad=p)) for p in (32, 16, 0)
    }
    if args.hed:
        variants["HED (edge-tuned), zero pad"] = hed_variant(args.hed)
    print(f"{len(targets)} faces, MTCNN finds {sum(len(f.boxes) > 0 for f in faces)}; 128² masks")
    print(f"{'mask':32s} {'focus':>7s} {'95% CI':>15s} {'border':>7s} {'95% CI':>15s}")
    for name, fn in variants.items():
        focus, border = [], []
        for lo in range(0, len(targets), 64):
            masks = masks_from_features(fn(targets[lo : lo + 64]), (128, 128))[:, 0].numpy()
            for mask, face in zip(masks, faces[lo : lo + 64], strict=True):
                if len(face.boxes):
                    f, b = focus_and_border(mask, face.boxes[0] / face.scale, face.landmarks[0] / face.scale)
                    focus.append(f)
                    border.append(b)
        fa, ba = np.array(focus), np.array(border)
        (fl, fh), (bl, bh) = bootstrap(fa), bootstrap(ba)
        print(f"{name:32s} {fa.mean():7.3f} [{fl:6.3f}, {fh:6.3f}] {ba.mean():7.3f} [{bl:6.3f}, {bh:6.3f}]")


if __name__ == "__main__":
    main()
