"""Replan what is left of a job from the photographed sheet.

At the end of a pass (after a clean, the arm over the towel) the strokes the brush in the gripper
still has to paint are planned afresh — as many as were left, at that brush's width, in the
paints the job already uses, with the plan's own planner — starting from the canvas as
photographed, so paint that skipped and strokes that landed off are painted over. Strokes of the
brushes still to come are kept; each is replanned in turn once its brush is at work.

The result is a new strokes file holding the strokes already painted (in the order painted), then
the new ones, then those kept, and the :class:`~brushbot.robot.plan.Start` the compiler continues
from (which paints are in which pot, which brush, where the tip is), so the compiled rest asks for
no paint a second time. The file is written before the journal points at it: a job killed while
replanning resumes the plan it was painting and replans again.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path

import cv2
import numpy as np
import torch

from brushbot.core import strokes_file
from brushbot.core.brush import Brush
from brushbot.core.errors import InputError
from brushbot.core.geometry import shorten
from brushbot.core.image_io import read_photo
from brushbot.core.painting import Painting, PaletteColor
from brushbot.core.palette import nearest
from brushbot.planners.base import Planner
from brushbot.robot.compiler import compile_plan
from brushbot.robot.errors import UnreachableError
from brushbot.robot.estimate import estimate
from brushbot.robot.job import Job
from brushbot.robot.journal import file_sha256
from brushbot.robot.passes import brush_of_strokes
from brushbot.robot.plan import Plan, Start

#: Planning width for a plan that does not record its own.
DEFAULT_PX = 128


@dataclass(frozen=True)
class ReplanSettings:
    """How a job replans: every ``every`` strokes (at the next clean), towards ``target``."""

    every: int
    target: str  #: the photo the plan paints

    def to_dict(self) -> dict:
        return {"every": self.every, "target": self.target}


def find_target(painting: Painting, given: Path | None, strokes_path: Path) -> tuple[str | None, str]:
    """The photo to replan towards: ``given``, else the plan's recorded source (as recorded, or next
    to the strokes file) if its bytes are the ones planned from. Returns (path, why not)."""
    if given is not None:
        read_photo(given)  # a photo the user names must be readable: fail before anything moves
        return str(given.resolve()), ""
    recorded = painting.meta.get("source_path")
    if not recorded:
        return None, "the plan does not record its photo; give it with --target PHOTO"
    for p in (Path(recorded), strokes_path.parent / Path(recorded).name):
        if p.is_file():
            sha = painting.meta.get("source_sha256")
            if sha and file_sha256(p) != sha:
                return None, f"{p} is not the photo the plan was made from (it changed); give it with --target"
            return str(p.resolve()), ""
    return None, f"the plan's photo {recorded} is not found; give it with --target PHOTO"


def target_image(path: str, painting: Painting) -> np.ndarray:
    """The photo at the plan's planning size (float RGB)."""
    w, h = _size(painting)
    try:
        img = read_photo(path).image
    except InputError as exc:
        raise InputError(f"replanning: {exc}") from None
    return cv2.resize(img, (w, h), interpolation=cv2.INTER_AREA).astype(np.float32)


def _size(painting: Painting) -> tuple[int, int]:
    px = painting.meta.get("px")
    w = int(px[0]) if px else DEFAULT_PX
    return w, max(1, int(round(w * painting.canvas.aspect)))


def planner_of(painting: Painting) -> Planner:
    """The planner the plan records (planner, reward, policy, seed, samples)."""
    from brushbot.planners.bundles import BundleSettings
    from brushbot.planners.registry import make_planner

    m = painting.meta
    name = str(m.get("planner", "greedy"))
    bundles = BundleSettings(samples=int(m.get("samples", 1))) if name != "search" else None
    return make_planner(name, reward=m.get("reward") if name != "policy" else None, policy=m.get("policy"),
                        seed=int(m.get("seed", 0)), bundles=bundles)


def strokes_since_replan(job: Job) -> int:
    """Strokes painted since the job started or last replanned."""
    last = job.journal.replans[-1]["after_strokes"] if job.journal.replans else 0
    return painted_count(job) - int(last)


def painted_count(job: Job) -> int:
    """Strokes of the whole job on the sheet by the journal's step."""
    before = job.plan.start.painted if job.plan.start is not None else 0
    return before + len(_painted(job.plan, job.painting, job.journal.done, job.journal.skipped))


def _painted(plan: Plan, painting: Painting, k: int, skipped: list[int]) -> list[int]:
    return [u.stroke for u in plan.units if u.kind == "stroke" and u.end <= k
            and int(painting.ids[u.stroke]) not in skipped]


def start_at(plan: Plan, k: int, painted: int, brush_mm: float) -> Start:
    """Pots, mixed paints and tip when step ``k`` (the end of a clean) is reached."""
    s = plan.start
    pots = list(s.pots) if s is not None else []
    mixed = set(s.mixed) if s is not None else set()
    for u in plan.units:
        if u.kind == "prompt" and u.pot >= 0 and u.start < k:
            pots += [-1] * (u.pot + 1 - len(pots))
            pots[u.pot] = u.color
            mixed.add(u.color)
    tip = plan.steps[k - 1].tip
    return Start(painted, tuple(pots), tuple(sorted(mixed)), brush_mm, tip)


@dataclass(frozen=True)
class Replanned:
    job: Job  #: the job continuing with the new plan (same journal)
    entry: dict  #: what the journal records of the replan


def replan(job: Job, k: int, canvas: np.ndarray, target: np.ndarray, planner: Planner) -> Replanned | str:
    """Plan the rest of the gripper's brush from ``canvas`` (the photographed canvas, float RGB,
    any size) at step ``k``; returns the continued job, or why nothing was replanned."""
    t0 = time.perf_counter()
    plan, p, j = job.plan, job.painting, job.journal
    before = plan.start.painted if plan.start is not None else 0
    done = _painted(plan, p, k, j.skipped)
    left = [u.stroke for u in plan.units if u.kind == "stroke" and u.end > k and int(p.ids[u.stroke]) not in j.skipped]
    brush = plan.units[plan.steps[k - 1].unit].brush
    which = brush_of_strokes(p, plan.brushes)
    mine = [i for i in left if which[i] == brush]
    kept = [i for i in left if which[i] != brush]
    if not mine:
        return "nothing left for this brush"
    width = float(np.median(np.asarray(p.widths)[mine]))
    used = np.unique(np.concatenate([np.arange(before), done, left]).astype(np.int64))
    paints, color_of = _paints(p, used)
    h, w = target.shape[:2]
    seen = cv2.resize(np.asarray(canvas, np.float32), (w, h), interpolation=cv2.INTER_AREA)
    out = planner.plan(_tensor(target), len(mine), Brush(width=width, max_length=p.brush.max_length),
                       canvas=_tensor(seen), palette=torch.tensor(np.array([c.rgb for c in paints]),
                                                                   dtype=torch.float32))
    ctrl = shorten(out.ctrl[0].numpy().astype(np.float64), p.brush.max_length)
    pick = nearest(out.rgb[0].numpy().astype(np.float64), paints)
    new = _continued(p, [*range(before), *done], ctrl, pick, paints, color_of, width, kept)
    start = start_at(plan, k, before + len(done), plan.brushes[brush].width_mm)
    try:
        new_plan = compile_plan(new, job.cal, job.opts, start)
    except UnreachableError as exc:
        return f"the replanned strokes cannot be painted ({exc})"
    path = Path(j.path + ".replans") / f"plan{len(j.replans) + 1:02d}-after{start.painted}.json"
    strokes_file.save(new, path)  # before the journal names it: a kill now resumes the old plan
    entry = {"after_strokes": start.painted, "step": k, "photo": j.photos[-1]["photo"] if j.photos else None,
             "strokes": len(mine), "brush_mm": plan.brushes[brush].width_mm, "kept": len(kept),
             "strokes_file": str(path), "seconds": round(time.perf_counter() - t0, 2)}
    j.replans.append(entry)
    j.strokes_path, j.strokes_sha256 = str(path), file_sha256(path)
    j.total_steps, j.done, j.inflight, j.start = len(new_plan.steps), 0, None, start.to_dict()
    j.paint = {"color": -1, "pot": -1, "used_mm": 0.0}  # the brush was just cleaned
    j.save()
    return Replanned(replace(job, painting=new, plan=new_plan, est=estimate(new_plan)), entry)


def _paints(p: Painting, used: np.ndarray) -> tuple[list[PaletteColor], list[int]]:
    """The paints the job uses (no replan asks for another) and each one's colour index in ``p``."""
    rgb, first = np.unique(np.round(p.rgb[used], 6), axis=0, return_index=True)
    return [PaletteColor(tuple(float(v) for v in c)) for c in rgb], [int(p.color[used[i]]) for i in first]


def _continued(p: Painting, painted: list[int], ctrl: np.ndarray, pick: np.ndarray, paints: list[PaletteColor],
               color_of: list[int], width: float, kept: list[int]) -> Painting:
    """Painted strokes, then the new ones, then those kept; ids stay, new strokes get new ones."""
    old = [*painted, *kept]
    n_new = len(ctrl)
    at = np.r_[np.arange(len(painted)), len(painted) + n_new + np.arange(len(kept))].astype(np.int64)
    total = len(old) + n_new
    all_ctrl = np.empty((total, 3, 2))
    all_rgb = np.empty((total, 3))
    color, ids, widths = np.empty(total, np.int64), np.empty(total, np.int64), np.empty(total)
    all_ctrl[at], all_rgb[at], color[at] = p.ctrl[old], p.rgb[old], p.color[old]
    ids[at], widths[at] = p.ids[old], np.asarray(p.widths)[old]
    fresh = np.arange(len(painted), len(painted) + n_new)
    all_ctrl[fresh], all_rgb[fresh] = ctrl, np.array([paints[i].rgb for i in pick]).reshape(-1, 3)
    color[fresh], widths[fresh] = np.array([color_of[i] for i in pick], np.int64), width
    ids[fresh] = int(p.ids.max(initial=-1)) + 1 + np.arange(n_new)
    return Painting(p.canvas, p.brush, all_ctrl, all_rgb, color, ids, p.palette, dict(p.meta), widths)


def _tensor(img: np.ndarray) -> torch.Tensor:
    return torch.from_numpy(np.ascontiguousarray(img.transpose(2, 0, 1), dtype=np.float32))[None]
