"""After each pass, photograph the sheet and log photo, rectified canvas and difference in the job.

A pass ends where the brush is cleaned (a colour is done) and at the end of the job; the arm is
then over the water or the towel, out of the sheet's way. Files go next to the journal
(``<journal>.photos/``); each pass adds one entry to the journal's ``photos``, so a resumed job
keeps them. A photo the markers cannot be found in is logged with its reason and painting goes on.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from brushbot.core.atomic import atomic_path
from brushbot.core.painting import Painting
from brushbot.robot.calibration import Calibration
from brushbot.robot.camera.compare import crop_canvas, expected_canvas, strokes_painted
from brushbot.robot.camera.rectify import SheetNotFound, rectify
from brushbot.robot.camera.source import Camera
from brushbot.robot.journal import Journal
from brushbot.robot.plan import Plan

#: Resolution of the rectified canvas and of the comparison.
PX_PER_MM = 2.0


class PassLog:
    """Called by the runner with the step reached at the end of each pass."""

    def __init__(self, camera: Camera, plan: Plan, painting: Painting, cal: Calibration, journal: Journal) -> None:
        self.camera, self.plan, self.painting, self.cal, self.journal = camera, plan, painting, cal, journal
        self.folder = Path(journal.path + ".photos")

    def __call__(self, done: int) -> dict | None:
        """Photograph and log the pass; None when nothing was painted since the last photo."""
        j, c = self.journal, self.painting.canvas
        painted = strokes_painted(self.plan, self.painting, done, j.skipped)
        if self.plan.start is not None:  # a replanned job: its file begins with the strokes painted before
            painted = np.r_[np.arange(self.plan.start.painted), painted].astype(np.int64)
        if j.photos and j.photos[-1]["strokes"] == len(painted):
            return None
        stem = f"pass{len(j.photos) + 1:02d}-step{done}"
        photo = self.camera()
        entry: dict = {"step": done, "strokes": len(painted), "photo": str(self._write(f"{stem}-photo.png", photo))}
        try:
            r = rectify(photo, self.cal.paper.width_mm, self.cal.paper.height_mm, px_per_mm=PX_PER_MM)
        except SheetNotFound as exc:
            entry["error"] = str(exc)
        else:
            seen = crop_canvas(r.sheet, PX_PER_MM, (self.cal.paper.width_mm, self.cal.paper.height_mm),
                               (c.width_mm, c.height_mm))
            want = expected_canvas(self.painting, painted, seen.shape[1])[: seen.shape[0]]
            seen = seen[: want.shape[0]]
            diff = np.abs(seen - want).max(-1)
            entry.update(markers=len(r.found), reproj_mm=round(r.reproj_mm, 3), mse=round(sheet_mse(seen, want), 5),
                         rectified=str(self._write(f"{stem}-canvas.png", _bgr(seen))),
                         difference=str(self._write(f"{stem}-difference.png", _u8(diff))))
        j.photos.append(entry)
        j.save()
        return entry

    def _write(self, name: str, img: np.ndarray) -> Path:
        path = self.folder / name
        with atomic_path(path) as tmp:
            cv2.imwrite(str(tmp), img)
        return path


def _u8(img: np.ndarray) -> np.ndarray:
    return np.clip(img * 255.0 + 0.5, 0, 255).astype(np.uint8)


def _bgr(rgb: np.ndarray) -> np.ndarray:
    return cv2.cvtColor(_u8(rgb), cv2.COLOR_RGB2BGR)


def sheet_mse(seen: np.ndarray, want: np.ndarray) -> float:
    """The photographed canvas against the expected one (float RGB of one size), by the one MSE."""
    import torch

    from brushbot.objectives.losses import mse

    return float(mse(torch.from_numpy(np.ascontiguousarray(seen, np.float32))[None],
                     torch.from_numpy(np.ascontiguousarray(want, np.float32))[None])[0])
