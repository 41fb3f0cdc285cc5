"""The evaluation loop: paint a batch of targets with each planner, then replay the strokes and
score the canvases at every checkpoint (quality metrics and face detection), all batched.

A planner is anything with ``plan(targets, strokes, brush, masks=...) -> Plan``; the strokes are
re-rendered from a white canvas with the differentiable rasteriser, so every planner is judged on
the same renderer.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import torch

from brushbot.core.brush import Brush
from brushbot.evaluate import feature_distance, metrics
from brushbot.evaluate.replay import paint_in_place
from brushbot.evaluate.schedule import GRID_STROKES, checkpoints
from brushbot.perception.content_mask import content_masks
from brushbot.perception.haar import HaarFaceDetector
from brushbot.perception.mtcnn import MTCNN, MTCNNConfig
from brushbot.planners.base import Planner
from brushbot.render.raster import blank

#: ``progress(planner_name, images_done, images_total)``.
Progress = Callable[[str, int, int], None]
METRICS = ("mse", "psnr", "ssim", "cm_mse", "face_prob")
#: With ``EvalConfig(haar=True)``: 1.0 where OpenCV's Haar cascade finds a face, else 0.0.
HAAR = "haar_face"


@dataclass(frozen=True)
class EvalConfig:
    strokes: int = 750
    every: int | None = None  #: record every N strokes (1 = after each stroke); None = dense default
    grid_strokes: tuple[int, ...] = GRID_STROKES
    grid_samples: int = 8  #: how many of the first images get a stroke grid
    threshold: float = 0.5  #: MTCNN probability above which a face counts
    batch: int = 50  #: targets painted together
    haar: bool = False  #: also run the Haar cascade (a second opinion; ~30 ms per canvas)
    brush: Brush = field(default_factory=Brush)


@dataclass
class EvalResult:
    names: list[str]  #: image names, in order
    steps: list[int]  #: checkpoint stroke counts
    #: planner → metric → ``(images, checkpoints)`` array
    curves: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    #: planner → ``(samples, len(grid_strokes(config)), H, W, 3)`` uint8 canvases
    grids: dict[str, np.ndarray] = field(default_factory=dict)
    targets_preview: np.ndarray | None = None  #: ``(samples, H, W, 3)`` uint8
    feature_distance: dict[str, float] = field(default_factory=dict)
    paint_seconds: dict[str, float] = field(default_factory=dict)
    score_seconds: float = 0.0
    config: EvalConfig = field(default_factory=EvalConfig)


def grid_strokes(cfg: EvalConfig) -> list[int]:
    """The grid's columns: the configured counts below the budget, then the budget itself."""
    return [n for n in cfg.grid_strokes if n < cfg.strokes] + [cfg.strokes]


def _uint8(x: torch.Tensor) -> np.ndarray:
    return (x.clamp(0, 1).permute(0, 2, 3, 1).cpu().numpy() * 255.0 + 0.5).astype(np.uint8)


def metric_names(cfg: EvalConfig) -> tuple[str, ...]:
    return (*METRICS, HAAR) if cfg.haar else METRICS


def _score(canvas: torch.Tensor, target: torch.Tensor, mask: torch.Tensor, detector: MTCNN,
           haar: HaarFaceDetector | None) -> dict[str, np.ndarray]:
    out = {
        "mse": metrics.mse(canvas, target).numpy(),
        "psnr": metrics.psnr(canvas, target).numpy(),
        "ssim": metrics.ssim(canvas, target).numpy(),
        "cm_mse": metrics.weighted_mse(canvas, target, mask).numpy(),
        "face_prob": detector.face_probs(canvas),
    }
    if haar is not None:
        out[HAAR] = haar.face_probs(canvas)
    return out


def evaluate(planners: dict[str, Planner], targets: torch.Tensor, names: list[str],
             config: EvalConfig | None = None, progress: Progress | None = None) -> EvalResult:
    """Paint ``targets`` ``(N, 3, H, W)`` with every planner and score them along the way."""
    cfg = config or EvalConfig()
    steps = checkpoints(cfg.strokes, cfg.every, cfg.grid_strokes)
    grid_cols = [steps.index(n) for n in grid_strokes(cfg)]
    detector = MTCNN(MTCNNConfig(threshold=cfg.threshold))  # the paper: canvases seen at 128 px
    haar = HaarFaceDetector() if cfg.haar else None
    res = EvalResult(names=list(names), steps=steps, config=cfg)
    n = len(targets)
    per = {p: {m: np.zeros((n, len(steps))) for m in metric_names(cfg)} for p in planners}
    grids: dict[str, list[np.ndarray]] = {p: [] for p in planners}
    finals: dict[str, list[np.ndarray]] = {p: [] for p in planners}
    target_feats = []
    score_t = 0.0
    for lo in range(0, n, cfg.batch):
        tgt = targets[lo : lo + cfg.batch].float()
        b = len(tgt)
        t0 = time.perf_counter()
        masks = content_masks(tgt)
        target_feats.append(feature_distance.features(tgt))
        score_t += time.perf_counter() - t0
        for name, planner in planners.items():
            t0 = time.perf_counter()
            with torch.no_grad():
                plan = planner.plan(tgt, cfg.strokes, cfg.brush, masks=masks)
            res.paint_seconds[name] = res.paint_seconds.get(name, 0.0) + time.perf_counter() - t0
            t0 = time.perf_counter()
            ctrl, rgb = plan.ctrl.float(), plan.rgb.float()
            canvas = blank(b, *tgt.shape[-2:]).contiguous()
            done, snaps = 0, []
            for k, c in enumerate(steps):
                c_eff = min(c, ctrl.shape[1])  # a planner may stop early: its canvas stays as is
                paint_in_place(canvas, ctrl[:, done:c_eff], rgb[:, done:c_eff], cfg.brush)
                done = c_eff
                for m, v in _score(canvas, tgt, masks, detector, haar).items():
                    per[name][m][lo : lo + b, k] = v
                if k in grid_cols:
                    snaps.append(_uint8(canvas))
            keep = max(0, min(b, cfg.grid_samples - lo))
            if keep and snaps:
                grids[name].append(np.stack(snaps, axis=1)[:keep])
            finals[name].append(feature_distance.features(canvas))
            score_t += time.perf_counter() - t0
            if progress:
                progress(name, lo + b, n)
    res.curves = per
    res.grids = {p: np.concatenate(g) for p, g in grids.items() if g}
    res.targets_preview = _uint8(targets[: cfg.grid_samples].float())
    tf = np.concatenate(target_feats)
    res.feature_distance = {p: feature_distance.frechet_distance(np.concatenate(f), tf)
                            for p, f in finals.items()}
    res.score_seconds = score_t
    return res
