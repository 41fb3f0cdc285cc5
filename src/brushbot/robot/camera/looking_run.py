"""A job that looks at its sheet: the runner, with a photo after every pass and, when asked, the
rest replanned from it (camera/replan.py), the job then going on with the new plan.

Without a camera this is the plain runner. With one, every clean and the end of the job are
photographed and logged (camera/pass_log.py); once ``every`` strokes have been painted since the
last replan, the next clean's photo replans the rest of that brush's strokes. The journal is one
object throughout, so Ctrl-C, a fault or ``kill -9`` at any point leaves it naming the plan the arm
is painting, and ``robot resume`` goes on with that plan; a replan that was due when the job
stopped is made on resume, from the photo already logged.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import cv2
import numpy as np

from brushbot.planners.base import Planner
from brushbot.robot.camera.pass_log import PassLog
from brushbot.robot.camera.replan import (
    Replanned,
    ReplanSettings,
    painted_count,
    planner_of,
    replan,
    strokes_since_replan,
    target_image,
)
from brushbot.robot.camera.source import Camera
from brushbot.robot.job import Job
from brushbot.robot.link import Link
from brushbot.robot.runner import Runner, RunnerUI, RunResult

#: What the user is told of each photo and replan (journal entries: camera/pass_log.py, replan.py).
Report = Callable[[str, dict], None]


@dataclass(frozen=True)
class Eye:
    """The camera, and what to tell the user of each photo (``"photo"``) and replan (``"replan"``)."""

    camera: Camera
    report: Report


class _Switch(Exception):
    def __init__(self, replanned: Replanned) -> None:
        self.replanned = replanned


class _Continued:
    """The user's UI for a plan that continues an earlier one: progress counts the whole job."""

    def __init__(self, ui: RunnerUI, before: int) -> None:
        self.ui, self.before = ui, before

    def ask_mix(self, color: int, hex_color: str, share: float, pot: int, ml: float = 0.0,
                previous: str | None = None) -> None:
        self.ui.ask_mix(color, hex_color, share, pot, ml, previous)

    def confirm_pots(self, pots: list[tuple[int, int, str]]) -> None:
        self.ui.confirm_pots(pots)

    def change_brush(self, brush_mm: float) -> None:
        self.ui.change_brush(brush_mm)

    def progress(self, done: int, total: int, strokes_done: int, strokes_total: int, eta_s: float) -> None:
        self.ui.progress(done, total, strokes_done + self.before, strokes_total + self.before, eta_s)

    def pause_requested(self) -> bool:
        return self.ui.pause_requested()

    def pause_menu(self) -> str:
        return self.ui.pause_menu()

    def note(self, text: str) -> None:
        self.ui.note(text)


class LookingRun:
    """Run ``job`` to its end on ``link``, through every replan; ``job`` is the one being painted."""

    def __init__(self, job: Job, link: Link, ui: RunnerUI, eye: Eye | None,
                 follow: Callable[[Job], None] | None = None) -> None:
        self.job, self.link, self.ui, self.eye = job, link, ui, eye
        self.follow = follow  # told of each new job (a UI that shows the plan's prompts)
        self.runner: Runner | None = None
        settings = job.journal.replan if eye is not None else None
        self.settings = ReplanSettings(**settings) if settings else None
        self._target: np.ndarray | None = None
        self._planner: Planner | None = None

    def strokes_done(self) -> int:
        return painted_count(self.job)

    def strokes_total(self) -> int:
        before = self.job.plan.start.painted if self.job.plan.start is not None else 0
        return before + self.job.est.strokes

    def run(self, resume: bool) -> RunResult:
        j = self.job.journal
        if resume and self._due(j.done):
            self._replan_or_go_on(j.done)
        while True:
            start = self.job.plan.start
            ui = _Continued(self.ui, start.painted) if start is not None else self.ui
            log = PassLog(self.eye.camera, self.job.plan, self.job.painting, self.job.cal, j) if self.eye else None
            self.runner = Runner(self.job.plan, self.job.painting, self.job.cal, self.job.opts, self.link, j, ui,
                                 self.job.est.step_s, None if log is None else lambda k, log=log: self._after(log, k))
            try:
                result = self.runner.run(resume=resume)
            except _Switch as s:
                self._switch(s.replanned)
                resume = False  # the new plan begins where the old one stopped: over the towel
                continue
            return RunResult(self.strokes_done(), result.retransmits, result.recoveries)

    def _after(self, log: PassLog, k: int) -> None:
        """The runner's after-pass hook: photograph, log, and replan when one is due."""
        assert self.eye is not None
        entry = log(k)
        if entry is not None:
            self.eye.report("photo", entry)
        if k < len(self.job.plan.steps) and self._due(k):
            self._replan_or_go_on(k)

    def _due(self, k: int) -> bool:
        """A replan is due at step ``k``: the end of a clean, ``every`` strokes after the last one."""
        plan = self.job.plan
        if self.settings is None or self.settings.every <= 0 or not 0 < k < len(plan.steps):
            return False
        u = plan.units[plan.steps[k - 1].unit]
        if u.kind != "clean" or u.end != k or not any(v.kind == "stroke" and v.end > k for v in plan.units):
            return False
        return strokes_since_replan(self.job) >= self.settings.every

    def _replan_or_go_on(self, k: int) -> None:
        """Replan from the last photo (raising :class:`_Switch` inside the runner) or log why not."""
        j = self.job.journal
        photo = j.photos[-1] if j.photos else None
        why = None
        if photo is None or photo["strokes"] != painted_count(self.job):
            why = "no photo of the sheet as it is now"
        elif "rectified" not in photo:
            why = f"the photo shows no sheet ({photo.get('error', 'markers not found')})"
        if why is None:
            canvas = cv2.cvtColor(cv2.imread(photo["rectified"]), cv2.COLOR_BGR2RGB).astype(np.float32) / 255.0
            out = replan(self.job, k, canvas, self._target_image(), self._replanner())
            if isinstance(out, Replanned):
                if self.runner is None:  # on resume, before any runner: switch now
                    self._switch(out)
                    return
                raise _Switch(out)
            why = out
        entry = {"after_strokes": painted_count(self.job), "step": k, "not_replanned": why}
        j.replans.append(entry)
        j.save()
        assert self.eye is not None
        self.eye.report("replan", entry)

    def _switch(self, r: Replanned) -> None:
        self.job = r.job
        if self.follow is not None:
            self.follow(r.job)
        assert self.eye is not None
        self.eye.report("replan", r.entry)

    def _target_image(self) -> np.ndarray:
        if self._target is None:
            assert self.settings is not None
            self._target = target_image(self.settings.target, self.job.painting)
        return self._target

    def _replanner(self) -> Planner:
        if self._planner is None:
            self._planner = planner_of(self.job.painting)
        return self._planner
