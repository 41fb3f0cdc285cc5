"""The content-mask study (docs/RESULTS.md): one planner, only the weight map varies.

    python benchmarks/study_content_mask.py paint --planner default --faces ../shared/data/faces/val \
        --images 1000 --maps none,imagenet,hed,oracle,placebo --hed FILE -o study/default.npz
    python benchmarks/study_content_mask.py analyse study/default.npz [--plot study/default.png]

``compare --default … --search …`` sets the two planners side by side (MSE after 10 … 200
strokes, first detection) on the images both painted. ``--start`` paints a part of the set
(``--start 200 --images 200``: images 200–399) into its own file, so a long run keeps what it has
done; ``analyse`` joins the parts given in order.

Weight maps (128², per target): ``none`` (all ones: the planner's plain loss), ``imagenet`` (the
bundled mask), ``hed`` (HED's edge-tuned VGG-16, zero-padded, from ``--hed``), ``oracle`` (MTCNN's
box and landmarks of the target), ``placebo`` (the ImageNet mask of another image of the set);
``l2`` is the planner with its plain l2 loss.
Each painting is replayed every 5 strokes to 200 and scored: MTCNN face probability, Haar at
30/50/200, MSE, MSE inside the target's face box. ``analyse`` prints the pre-registered tables.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from brushbot.core.brush import Brush
from brushbot.core.image_folder import list_images
from brushbot.evaluate.images import load_targets
from brushbot.evaluate.replay import paint_in_place
from brushbot.perception.content_mask import content_masks, masks_from_features
from brushbot.perception.haar import HaarFaceDetector
from brushbot.perception.mtcnn import MTCNN, FaceResult
from brushbot.render.raster import blank

STROKES, EVERY = 200, 5
THRESHOLD = 0.5  #: MTCNN probability above which a face counts
HAAR_AT = (30, 50, 200)
#: Strokes to first detection for a painting with no detection within STROKES (censored; ranks last).
NEVER = STROKES + EVERY
ORACLE_SIGMA = 8.0  #: px at 128², landmark blobs of the oracle mask
ORACLE_BOX = 0.5  #: the oracle's weight inside the face box away from the landmarks


def oracle_masks(faces: list[FaceResult], size: int) -> torch.Tensor:
    """1 at the landmarks falling off over ~σ, 0.5 in the face box, 0 outside; all ones with no face."""
    yy, xx = np.mgrid[:size, :size].astype(np.float32)
    out = np.ones((len(faces), 1, size, size), np.float32)
    for i, f in enumerate(faces):
        if not len(f.boxes):
            continue
        x0, y0, x1, y1 = f.boxes[0] / f.scale
        m = np.where((xx >= x0) & (xx < x1) & (yy >= y0) & (yy < y1), ORACLE_BOX, 0.0)
        for x, y in f.landmarks[0] / f.scale:
            m = np.maximum(m, np.exp(-((xx - x) ** 2 + (yy - y) ** 2) / (2 * ORACLE_SIGMA**2)))
        out[i, 0] = m
    return torch.from_numpy(out)


def weight_maps(name: str, targets: torch.Tensor, faces: list[FaceResult], hed: Path | None) -> torch.Tensor:
    n, _, h, w = targets.shape
    if name in ("none", "l2"):
        return torch.ones(n, 1, h, w)
    if name == "imagenet":
        return content_masks(targets, "float32")
    if name == "placebo":
        return content_masks(targets, "float32").roll(n // 2, dims=0)
    if name == "oracle":
        return oracle_masks(faces, h)
    if name == "hed":
        if hed is None:
            raise SystemExit("--hed FILE is needed for the hed map")
        from bench_mask_focus import hed_variant

        run = hed_variant(hed)
        return torch.cat([masks_from_features(run(targets[lo : lo + 64]), (h, w)) for lo in range(0, n, 64)])
    raise SystemExit(f"unknown map {name!r}")


def make_planner(name: str, weights: str, grid: int | None = None):  # noqa: ANN201 - any Planner
    """The planners under study, as `brushbot paint --tiles 1 -k 0` builds them; the map ``l2``
    means the planner's own l2 loss (the baseline the targets name). ``grid``: the default
    planner's gain-map cells per side (None: its own)."""
    from dataclasses import replace

    from brushbot.planners.registry import make_planner as build

    if name == "default":
        reward = "l2" if weights == "l2" else "cm-l1"
        planner = build("greedy", reward=reward)
        return (planner if grid is None else replace(planner, grid=grid)), reward
    if name == "search":
        reward = "l2" if weights == "l2" else "cm-l1"
        return build("search", reward=reward), reward
    raise SystemExit(f"unknown planner {name!r}")


def score(planner, targets: torch.Tensor, masks: torch.Tensor, boxes: np.ndarray, batch: int
          ) -> dict[str, np.ndarray]:
    """Replay every 5 strokes. MTCNN runs only on canvases with no face found yet: ``found`` is
    cumulative ("a face within N strokes"), which is all the registered measures use."""
    detector, haar = MTCNN(), HaarFaceDetector()
    steps = list(range(EVERY, STROKES + 1, EVERY))
    n = len(targets)
    out = {"found": np.zeros((n, len(steps)), bool), "mse": np.zeros((n, len(steps))),
           "box_mse": np.zeros((n, len(steps))), "haar": np.zeros((n, len(HAAR_AT)))}
    brush = Brush()
    from rich.progress import track

    for lo in track(range(0, n, batch), description="painting"):
        tgt, m = targets[lo : lo + batch], masks[lo : lo + batch]
        rows = slice(lo, lo + len(tgt))
        with torch.no_grad():
            plan = planner.plan(tgt, STROKES, brush, masks=m)
        canvas, done = blank(len(tgt), *tgt.shape[-2:]).contiguous(), 0
        found = np.zeros(len(tgt), bool)
        box = torch.from_numpy(boxes[rows].reshape(len(tgt), -1).astype(np.float32))
        for k, c in enumerate(steps):
            c_eff = min(c, plan.ctrl.shape[1])
            paint_in_place(canvas, plan.ctrl[:, done:c_eff].float(), plan.rgb[:, done:c_eff].float(), brush)
            done = c_eff
            todo = np.flatnonzero(~found)
            if len(todo):
                found[todo] = detector.face_probs(canvas[todo]) > THRESHOLD
            out["found"][rows, k] = found
            err = (canvas - tgt).pow(2).mean(1).flatten(1)
            out["mse"][rows, k] = err.mean(1).numpy()
            out["box_mse"][rows, k] = ((err * box).sum(1) / box.sum(1).clamp_min(1)).numpy()
            if c in HAAR_AT:
                out["haar"][rows, HAAR_AT.index(c)] = haar.face_probs(canvas)
    out["steps"] = np.array(steps)
    return out


def face_boxes(targets: torch.Tensor) -> tuple[list[FaceResult], np.ndarray]:
    """MTCNN's faces of 128² targets and each one's first face box as a pixel mask (all False
    with no face): where the face-box MSE is measured."""
    faces = MTCNN().detect(targets)
    boxes = np.zeros((len(targets), 128, 128), bool)
    for i, f in enumerate(faces):
        if len(f.boxes):
            x0, y0, x1, y1 = np.clip(f.boxes[0] / f.scale, 0, 128).round().astype(int)
            boxes[i, y0:y1, x0:x1] = True
    return faces, boxes


def paint(args: argparse.Namespace) -> None:
    torch.manual_seed(0)
    paths = list_images(args.faces, args.start + args.images)[args.start:]
    targets = load_targets(paths, 128)
    faces, boxes = face_boxes(targets)
    results: dict[str, np.ndarray] = {"names": np.array([p.name for p in paths]),
                                      "target_face": np.array([len(f.boxes) > 0 for f in faces])}
    if args.out.exists():
        results.update(dict(np.load(args.out)))
    for name in args.maps.split(","):
        if f"{name}.found" in results:
            continue
        masks = weight_maps(name, targets, faces, args.hed)
        planner, reward = make_planner(args.planner, name, args.grid)
        if args.planner == "default":
            results["grid"] = np.array(planner.grid)
        for key, value in score(planner, targets, masks, boxes, args.batch).items():
            results[f"{name}.{key}"] = value
        args.out.parent.mkdir(parents=True, exist_ok=True)
        np.savez(args.out.with_suffix(".tmp.npz"), **results)
        args.out.with_suffix(".tmp.npz").replace(args.out)
        print(f"{name}: done ({reward} loss, {args.planner} planner)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("paint")
    p.add_argument("--planner", choices=("default", "search"), default="default")
    p.add_argument("--faces", type=Path, required=True)
    p.add_argument("--images", type=int, default=1000)
    p.add_argument("--start", type=int, default=0, help="skip this many images (paint a set in parts)")
    p.add_argument("--maps", default="none,imagenet,hed,oracle,placebo")
    p.add_argument("--hed", type=Path, default=None)
    p.add_argument("--batch", type=int, default=50)
    p.add_argument("--grid", type=int, default=None,
                   help="the default planner's gain-map cells per side (default: its own)")
    p.add_argument("-o", "--out", type=Path, required=True)
    a = sub.add_parser("analyse")
    a.add_argument("results", type=Path, nargs="+", help="one file, or the parts of one set in order")
    a.add_argument("--plot", type=Path, default=None)
    c = sub.add_parser("compare", help="the default planner against the search planner, MSE and detection")
    c.add_argument("--default", type=Path, nargs="+", required=True, help="the default planner's parts, in order")
    c.add_argument("--search", type=Path, nargs="+", required=True, help="the search planner's parts, in order")
    c.add_argument("--map", default="l2")
    c.add_argument("--labels", nargs=2, default=("default", "search"), help="the two planners' names in the table")
    c.add_argument("--search-map", default=None, help="the second planner's weight map (default: --map)")
    args = ap.parse_args()
    if args.cmd == "paint":
        paint(args)
    elif args.cmd == "compare":
        from study_analysis import compare

        compare(args.default, args.search, args.map, labels=tuple(args.labels), other=args.search_map)
    else:
        from study_analysis import analyse

        analyse(args.results, args.plot)


if __name__ == "__main__":
    main()
