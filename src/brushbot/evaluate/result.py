"""What an evaluation is asked for and what it returns (kept apart from the loop that fills them,
so the shards computed on workers and the outputs written from them share one definition)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from brushbot.core.brush import Brush
from brushbot.evaluate.schedule import GRID_STROKES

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
    batch: int = 50  #: targets painted together (one shard: its results do not depend on the workers)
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
    paint_seconds: dict[str, float] = field(default_factory=dict)  #: summed over the shards (and workers)
    score_seconds: float = 0.0
    config: EvalConfig = field(default_factory=EvalConfig)
    reused_shards: int = 0  #: shards found finished in the run folder


def grid_strokes(cfg: EvalConfig) -> list[int]:
    """The grid's columns: the configured counts below the budget, then the budget itself."""
    return [n for n in cfg.grid_strokes if n < cfg.strokes] + [cfg.strokes]


def metric_names(cfg: EvalConfig) -> tuple[str, ...]:
    return (*METRICS, HAAR) if cfg.haar else METRICS
