"""`brushbot paint` as a library call: a photo file, the options a user gave, the painting's files.

Every option of the command is a field of one of :data:`OPTIONS` (with its default and help
there); :func:`prepare` takes the ones given, checks how they combine, reads the photo and picks
the planner; :func:`paint` plans; :func:`write` writes the files (``render/files.py``). A caller
that gives nothing gets the command's defaults.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from brushbot.arm_plan import ArmBudget
from brushbot.core.errors import InputError
from brushbot.core.image_io import Photo, read_photo
from brushbot.core.options import option
from brushbot.painter import PaintOptions, PaintResult, paint_image
from brushbot.planners.bundle_settings import BundleSettings
from brushbot.planners.registry import PlannerChoice
from brushbot.render.files import FileOptions, Written, write_painting

if TYPE_CHECKING:
    from brushbot.arm_plan import ArmPlan
    from brushbot.planners.base import Planner, Progress


@dataclass(frozen=True)
class JobOptions:
    """What the painting is for: the arm's sheet, or a canvas weighted by the user's own mask."""

    arm: bool = option(False, "Plan for the robot arm: its sheet (the saved calibration, else the built-in arm), "
                              "its brushes coarse to fine, within --minutes; robot run paints it as is.")
    mask: Path | None = option(None, "Your own content mask (white = important): more effort there, the rest "
                                     "painted coarsely (the greedy and search planners then use the cm- form of "
                                     "--reward).", metavar="IMAGE")


#: The command's options, each config in the order its options are listed.
OPTIONS = (PaintOptions, PlannerChoice, JobOptions, ArmBudget, FileOptions, BundleSettings)
#: Options an --arm plan decides itself.
ARM_DECIDES = ("strokes", "tiles", "tile_strokes", "width_mm", "mask")


@dataclass
class PaintJob:
    """A photo read and a planner picked, ready to paint."""

    photo: Photo
    planner: Planner
    options: PaintOptions
    files: FileOptions
    mask: np.ndarray | None
    """The user's own mask at the working size."""
    arm: ArmBudget | None
    """The arm's time budget, for a plan the arm paints."""
    meta: dict[str, Any]


@dataclass
class Painted:
    """A job's painting, and its plan for the arm when it was made for one."""

    result: PaintResult
    arm: ArmPlan | None


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def prepare(photo: Path, **given: Any) -> PaintJob:
    """Check the options ``given`` (names of :data:`OPTIONS` fields; the rest take their
    defaults), read ``photo`` and pick the planner: everything that can fail on bad input fails
    here, before any painting."""
    known = {f.name for config in OPTIONS for f in fields(config)}
    if unknown := sorted(set(given) - known):
        raise TypeError(f"unknown paint options: {', '.join(unknown)}")
    paint, choice, job, budget, files, bundles = (
        config(**{f.name: given[f.name] for f in fields(config) if f.name in given}) for config in OPTIONS)
    if "minutes" in given and not job.arm:
        raise InputError("--minutes is the time budget of an --arm plan")
    if job.arm and (decided := [_flag(n) for n in ARM_DECIDES if given.get(n) is not None]):
        raise InputError("--arm plans its strokes, brushes and sheet from the time budget; drop " + ", ".join(decided))
    source = read_photo(photo)  # read and decoded once, hashed from the same bytes
    mask = None
    if job.mask is not None:
        from brushbot.perception.content_mask import load_mask_image

        h, w = source.image.shape[:2]
        mask = load_mask_image(job.mask, (max(1, round(paint.size * h / w)), paint.size))
    planner = choice.make(bundles, seed=paint.seed, masked=mask is not None)
    meta = {"source": source.name, "source_sha256": source.sha256, "source_path": str(photo), "reward": planner.reward,
            "policy": planner.policy_name if choice.name == "policy" else None,
            **({"samples": bundles.samples} if bundles.samples > 1 else {}),
            "command": "brushbot paint" + (" --arm" if job.arm else "")}
    return PaintJob(source, planner, paint, files, mask, budget if job.arm else None, meta)


def paint(job: PaintJob, progress: Progress | None = None) -> Painted:
    """Plan the painting (for the arm: within its time budget)."""
    if job.arm is not None:
        from brushbot.arm_plan import plan_for_arm

        plan = plan_for_arm(job.photo.image, job.planner, job.options, job.arm, progress=progress, meta=job.meta)
        return Painted(plan.result, plan)
    return Painted(paint_image(job.photo.image, job.planner, job.options, mask=job.mask, progress=progress,
                               meta=job.meta), None)


def write(job: PaintJob, painted: Painted, folder: Path) -> Written:
    """Write the painting's files into ``folder``."""
    return write_painting(painted.result.painting, painted.result.target, folder, job.files)
