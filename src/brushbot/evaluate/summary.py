"""Reading an evaluation: the paper's face-detection curve and per-planner summaries."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from brushbot.evaluate.result import EvalResult

#: Stroke budgets the summary table reports face detection for.
FACE_BUDGETS = (50, 100, 200)


def face_within(result: EvalResult, planner: str, metric: str = "face_prob") -> np.ndarray:
    """Share of paintings with a face detected at some checkpoint ≤ N, for each checkpoint N
    (the paper's Fig. 11; with sparse checkpoints a face seen only between two is missed).
    ``metric="haar_face"`` gives the same curve for the Haar cascade."""
    threshold = result.config.threshold if metric == "face_prob" else 0.5
    seen = result.curves[planner][metric] > threshold  # (images, checkpoints)
    return np.logical_or.accumulate(seen, axis=1).mean(axis=0)


def mean_curve(result: EvalResult, planner: str, metric: str) -> np.ndarray:
    return result.curves[planner][metric].mean(axis=0)


def at(result: EvalResult, values: np.ndarray, strokes: int) -> float:
    """A curve's value at the last checkpoint ≤ ``strokes``."""
    k = max(i for i, s in enumerate(result.steps) if s <= strokes)
    return float(values[k])


@dataclass
class SummaryRow:
    planner: str
    images: int
    face_within: dict[int, float]
    final: dict[str, float]
    feature_distance: float
    paint_seconds: float


def summarise(result: EvalResult) -> list[SummaryRow]:
    rows = []
    total = result.steps[-1]
    budgets = tuple(b for b in FACE_BUDGETS if b < total) + (total,)
    for p, curves in result.curves.items():
        fw = face_within(result, p)
        rows.append(SummaryRow(
            planner=p,
            images=len(result.names),
            face_within={b: at(result, fw, b) for b in budgets},
            final={m: float(v[:, -1].mean()) for m, v in curves.items()},
            feature_distance=result.feature_distance.get(p, float("nan")),
            paint_seconds=result.paint_seconds.get(p, 0.0),
        ))
    return rows
