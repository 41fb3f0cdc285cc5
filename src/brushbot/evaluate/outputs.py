"""Writing an evaluation to disk: per-checkpoint CSV, summary JSON, stroke grids."""

from __future__ import annotations

import csv
import json
from dataclasses import asdict
from pathlib import Path

import cv2
import numpy as np

from brushbot.core.atomic import atomic_open, atomic_path, write_text
from brushbot.evaluate.feature_distance import LABEL as FEATURE_LABEL
from brushbot.evaluate.result import HAAR, EvalResult, grid_strokes, metric_names
from brushbot.evaluate.summary import face_within, mean_curve, summarise


def write_csv(result: EvalResult, path: Path) -> None:
    """One row per planner × image × checkpoint."""
    with atomic_open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        names = metric_names(result.config)
        w.writerow(["planner", "image", "strokes", *names])
        for p, curves in result.curves.items():
            for i, name in enumerate(result.names):
                for k, s in enumerate(result.steps):
                    w.writerow([p, name, s, *(f"{curves[m][i, k]:.6g}" for m in names)])


def write_summary(result: EvalResult, path: Path, command: str = "") -> None:
    """Summary numbers and mean curves as JSON (what docs/RESULTS.md is written from)."""
    data = {
        "command": command,
        "images": len(result.names),
        "strokes": result.steps[-1],
        "threshold": result.config.threshold,
        "steps": result.steps,
        "feature_distance_label": FEATURE_LABEL,
        "planners": [asdict(r) for r in summarise(result)],
        "curves": {p: {"face_within": face_within(result, p).round(6).tolist(),
                       **({"haar_within": face_within(result, p, HAAR).round(6).tolist()}
                          if result.config.haar else {}),
                       **{m: mean_curve(result, p, m).round(6).tolist() for m in metric_names(result.config)}}
                   for p in result.curves},
        "paint_seconds": result.paint_seconds,
        "score_seconds": result.score_seconds,
    }
    write_text(path, json.dumps(data, indent=1) + "\n")


def _label(img: np.ndarray, text: str) -> np.ndarray:
    out = img.copy()
    cv2.putText(out, text, (4, out.shape[0] - 6), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 3, cv2.LINE_AA)
    cv2.putText(out, text, (4, out.shape[0] - 6), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1,
                cv2.LINE_AA)
    return out


def grid_image(result: EvalResult, sample: int, scale: int = 2) -> np.ndarray:
    """Rows = planners, columns = the grid stroke counts, then the target (the paper's human study).

    Cells are enlarged ``scale`` times (nearest neighbour) so the labels stay legible."""
    def cell(img: np.ndarray, text: str) -> np.ndarray:
        big = cv2.resize(img, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST) if scale > 1 else img
        return _label(big, text)

    cols = grid_strokes(result.config)
    rows = []
    for p, g in result.grids.items():
        cells = [cell(g[sample, j], f"{p} @{n}") for j, n in enumerate(cols)]
        rows.append(np.concatenate([*cells, cell(result.targets_preview[sample], "target")], axis=1))
    return np.concatenate(rows, axis=0)


def write_grids(result: EvalResult, folder: Path) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    n = min((len(g) for g in result.grids.values()), default=0)
    paths = []
    for i in range(n):
        path = folder / f"grid_{i:03d}_{Path(result.names[i]).stem}.png"
        with atomic_path(path, suffix=".png") as tmp:
            cv2.imwrite(str(tmp), grid_image(result, i)[..., ::-1])
        paths.append(path)
    return paths
