"""One shard of an evaluation: one planner painting one batch of targets, replayed and scored at
every checkpoint; and the targets' own features. Run in this process or on a worker.

A shard is exactly one of the serial loop's batches (``EvalConfig.batch``), and every planner
seeds itself per batch, so a shard's numbers are the same whichever worker computes it.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass

import numpy as np
import torch

from brushbot.evaluate import feature_distance, metrics
from brushbot.evaluate.replay import paint_in_place
from brushbot.evaluate.result import HAAR, EvalConfig, grid_strokes
from brushbot.evaluate.schedule import checkpoints
from brushbot.perception.content_mask import content_masks
from brushbot.perception.haar import HaarFaceDetector
from brushbot.perception.mtcnn import MTCNN, MTCNNConfig
from brushbot.planners.base import Planner
from brushbot.render.raster import blank

Arrays = dict[str, np.ndarray]


@functools.lru_cache(maxsize=4)
def _mtcnn(threshold: float) -> MTCNN:
    return MTCNN(MTCNNConfig(threshold=threshold))  # the paper: canvases seen at 128 px


@functools.lru_cache(maxsize=1)
def _haar() -> HaarFaceDetector:
    return HaarFaceDetector()


def uint8(x: torch.Tensor) -> np.ndarray:
    return (x.clamp(0, 1).permute(0, 2, 3, 1).cpu().numpy() * 255.0 + 0.5).astype(np.uint8)


def _score(canvas: torch.Tensor, target: torch.Tensor, mask: torch.Tensor, cfg: EvalConfig) -> Arrays:
    out = {
        "mse": metrics.mse(canvas, target).numpy(),
        "psnr": metrics.psnr(canvas, target).numpy(),
        "ssim": metrics.ssim(canvas, target).numpy(),
        "cm_mse": metrics.weighted_mse(canvas, target, mask).numpy(),
        "face_prob": _mtcnn(cfg.threshold).face_probs(canvas),
    }
    if cfg.haar:
        out[HAAR] = _haar().face_probs(canvas)
    return out


@dataclass(frozen=True)
class PaintTask:
    """``planner`` (called ``label`` in the outputs) paints ``targets`` (the batch of images from
    ``first`` on)."""

    label: str
    planner: Planner
    targets: torch.Tensor
    first: int
    config: EvalConfig

    def compute(self) -> Arrays:
        """``curve.<metric>`` ``(b, checkpoints)``, ``grid`` ``(keep, columns, H, W, 3)`` uint8 for
        the batch's images among the first ``grid_samples``, ``features`` ``(b, 1280)`` of the
        final canvases, and the seconds spent painting and scoring."""
        cfg = self.config
        tgt = self.targets.float()
        b = len(tgt)
        steps = checkpoints(cfg.strokes, cfg.every, cfg.grid_strokes)
        grid_cols = [steps.index(n) for n in grid_strokes(cfg)]
        t0 = time.perf_counter()
        masks = content_masks(tgt)
        score_t = time.perf_counter() - t0
        t0 = time.perf_counter()
        with torch.no_grad():
            plan = self.planner.plan(tgt, cfg.strokes, cfg.brush, masks=masks)
        paint_t = time.perf_counter() - t0
        t0 = time.perf_counter()
        ctrl, rgb = plan.ctrl.float(), plan.rgb.float()
        canvas = blank(b, *tgt.shape[-2:]).contiguous()
        curves: dict[str, np.ndarray] = {}
        done, snaps = 0, []
        for k, c in enumerate(steps):
            c_eff = min(c, ctrl.shape[1])  # a planner may stop early: its canvas stays as is
            paint_in_place(canvas, ctrl[:, done:c_eff], rgb[:, done:c_eff], cfg.brush)
            done = c_eff
            for m, v in _score(canvas, tgt, masks, cfg).items():
                curves.setdefault(m, np.zeros((b, len(steps))))[:, k] = v
            if k in grid_cols:
                snaps.append(uint8(canvas))
        keep = max(0, min(b, cfg.grid_samples - self.first))
        h, w = tgt.shape[-2:]
        grid = np.stack(snaps, axis=1)[:keep] if keep else np.zeros((0, len(grid_cols), h, w, 3), np.uint8)
        feats = feature_distance.features(canvas)
        score_t += time.perf_counter() - t0
        return {**{f"curve.{m}": v for m, v in curves.items()}, "grid": grid, "features": feats,
                "paint_seconds": np.float64(paint_t), "score_seconds": np.float64(score_t)}


@dataclass(frozen=True)
class TargetTask:
    """The Fréchet distance's reference: the features of a batch of targets."""

    targets: torch.Tensor

    def compute(self) -> Arrays:
        t0 = time.perf_counter()
        feats = feature_distance.features(self.targets.float())
        return {"features": feats, "score_seconds": np.float64(time.perf_counter() - t0)}


def compute(task: PaintTask | TargetTask) -> Arrays:
    """The shard function the engines run (a module-level function: workers import it)."""
    return task.compute()
