"""Starting and resuming jobs: load, compile, pin by hash, connect — shared by run and resume."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

from brushbot.core import strokes_file
from brushbot.core.painting import Painting
from brushbot.robot import calibration as calib
from brushbot.robot.brush_check import check_brush
from brushbot.robot.compiler import CompileOptions, compile_plan
from brushbot.robot.estimate import Estimate, estimate
from brushbot.robot.journal import Journal, default_path, file_sha256
from brushbot.robot.link import Link
from brushbot.robot.plan import Plan, Start
from brushbot.robot.transport import open_port


@dataclass
class Job:
    painting: Painting
    cal: calib.Calibration
    opts: CompileOptions
    plan: Plan
    est: Estimate
    journal: Journal
    calibrated: bool

    @property
    def strokes_total(self) -> int:
        """Strokes of the whole job (a replanned plan's file begins with the strokes painted before)."""
        return (self.plan.start.painted if self.plan.start is not None else 0) + self.est.strokes

    def strokes_done(self) -> int:
        """Strokes of the whole job finished by the journal's step."""
        before = self.plan.start.painted if self.plan.start is not None else 0
        return before + sum(1 for u in self.plan.units if u.kind == "stroke" and u.end <= self.journal.done)


def prepare(strokes: str | Path, cal_path: str | Path | None, port: str, opts: CompileOptions,
            journal_path: str | Path | None = None, brush: bool = True) -> Job:
    """Compile a new job (raises before anything moves if a point is out of reach or, with
    ``brush``, if the calibrated brush cannot paint the plan's strokes)."""
    painting = strokes_file.load(strokes)
    cal = calib.load(cal_path)
    if brush:
        check_brush(painting, cal)
    calibrated = cal_path is not None or calib.default_path().exists()
    plan = compile_plan(painting, cal, opts)
    journal = Journal(
        strokes_path=str(Path(strokes).resolve()), strokes_sha256=file_sha256(strokes),
        calibration_path=str(Path(cal_path).resolve()) if cal_path else None,
        calibration_sha256=cal.sha256(), port=port, options=asdict(opts), total_steps=len(plan.steps),
        path=str(journal_path or default_path()),
    )
    return Job(painting, cal, opts, plan, estimate(plan), journal, calibrated)


def reopen(journal_path: str | Path | None = None) -> Job:
    """The saved job, refusing if its strokes or calibration changed since it started."""
    j = Journal.load(journal_path)
    if not Path(j.strokes_path).exists():
        from brushbot.robot.errors import JobError

        raise JobError(f"the job's strokes file {j.strokes_path} is gone; cannot resume")
    cal = calib.load(j.calibration_path)
    j.check_unchanged(file_sha256(j.strokes_path), cal.sha256())
    painting = strokes_file.load(j.strokes_path)
    opts = CompileOptions(**j.options)
    plan = compile_plan(painting, cal, opts, Start.from_dict(j.start) if j.start else None)
    if len(plan.steps) != j.total_steps:
        from brushbot.robot.errors import JobError

        raise JobError("this brushbot compiles the job differently from the one that started it; "
                       "start a new job with `brushbot robot run`")
    return Job(painting, cal, opts, plan, estimate(plan), j, True)


def connect(port: str) -> Link:
    """Open the port and shake hands (one-line errors for every failure)."""
    ser = open_port(port)
    sim = float(getattr(ser, "time_scale", 1.0)) == 0.0
    link = Link(ser, margin_s=0.05 if sim else 1.5)
    try:
        link.handshake()
    except BaseException:
        ser.close()
        raise
    return link
