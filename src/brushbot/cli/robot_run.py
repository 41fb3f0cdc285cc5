"""`brushbot robot run` and `robot resume`: paint a plan on the arm, with prompts, progress and
the Ctrl-C pause."""

from __future__ import annotations

import signal
from collections.abc import Callable
from pathlib import Path
from types import FrameType

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

from brushbot.cli.errors import EXIT_INTERRUPTED
from brushbot.cli.robot_camera import camera_eye, replan_settings
from brushbot.cli.robot_console import ConsoleUI, console, fmt_time
from brushbot.cli.robot_estimate import compile_options, estimate_table, preflight, prompts_table
from brushbot.robot.errors import DeviceError
from brushbot.robot.job import Job, connect, prepare, reopen
from brushbot.robot.runner import Paused

RESUME_HINT = "resume with: brushbot robot resume"


def _stopped(job: Job, done: int) -> typer.Exit:
    """Ctrl-C: the journal says paused, the user is told how to go on, exit 130."""
    if job.journal.state != "paused":  # interrupted before the runner took over
        job.journal.state = "paused"
        job.journal.save()
    console.print(f"\nstopped by Ctrl-C; progress saved ({done} of {job.strokes_total} strokes)")
    console.print(RESUME_HINT, soft_wrap=True)
    return typer.Exit(EXIT_INTERRUPTED)


def _strokes_before(job: Job) -> int:
    return job.strokes_done()


def _execute(job: Job, port: str, resume: bool, yes: bool = False, camera: str | None = None) -> None:
    eye = camera_eye(camera)  # a camera that cannot be opened fails before anything moves
    try:
        link = connect(port)  # an Uno resets on open: up to 9 s of waiting for its banner
    except KeyboardInterrupt:
        raise _stopped(job, _strokes_before(job)) from None
    if not resume:  # only now: a mistyped port must not overwrite the job saved before
        job.journal.save()
    progress = Progress(TextColumn("painting"), BarColumn(), MofNCompleteColumn(),
                        TextColumn("strokes · ETA {task.fields[eta]}"), console=console,
                        transient=False)
    rest_s = float(job.est.step_s[job.journal.done:].sum())
    task = progress.add_task("paint", total=job.strokes_total, completed=_strokes_before(job), eta=fmt_time(rest_s))
    ui = ConsoleUI(job, link.ser, progress, task, yes=yes)

    def on_sigint(signum: int, frame: FrameType | None) -> None:
        if ui.interrupted or ui.at_prompt:  # stop now (the runner saves the journal, paused)
            raise KeyboardInterrupt
        ui.interrupted = True

    old = signal.signal(signal.SIGINT, on_sigint) if _main_thread() else None
    job.journal.port, job.journal.camera = port, camera
    from brushbot.robot.camera.looking_run import LookingRun

    runner = LookingRun(job, link, ui, eye, ui.follow)
    try:
        with progress:
            result = runner.run(resume=resume)
    except Paused:
        console.print(f"parked. {RESUME_HINT}")
        return
    except DeviceError as exc:
        raise DeviceError(f"{exc}; progress saved ({runner.job.strokes_done()} of {runner.job.strokes_total} "
                          f"strokes) — fix it, then {RESUME_HINT}") from None
    except KeyboardInterrupt:
        raise _stopped(runner.job, runner.job.strokes_done()) from None
    finally:
        if old is not None:
            signal.signal(signal.SIGINT, old)
        try:
            link.ser.close()
        except Exception:  # noqa: BLE001 - closing a vanished port must not hide the real error
            pass
    console.print(f"done: {result.strokes_done} strokes painted "
                  f"({result.retransmits} retransmissions, {result.recoveries} recoveries)")


def _compiling(make: Callable[[], Job]) -> Job:
    """Compile a job; Ctrl-C meanwhile says that nothing moved and nothing was saved."""
    try:
        return make()
    except KeyboardInterrupt:
        console.print("\nstopped by Ctrl-C while compiling the plan: nothing moved, no job saved")
        raise typer.Exit(EXIT_INTERRUPTED) from None


def _main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


def run_cmd(
    strokes: Path = typer.Argument(..., help="strokes.json to paint."),
    port: str = typer.Option(None, "--port", help="Serial port or URL (e.g. /dev/ttyACM0, sim://?png=out.png)."),
    calibration: Path | None = typer.Option(None, "--calibration", help="Calibration JSON (default: saved)."),
    group: int = typer.Option(1, "--group", help="Reorder by colour within windows of N strokes."),
    budget: float | None = typer.Option(None, "--budget", help="Paint budget in mm between dips."),
    dry_run: bool = typer.Option(False, "--dry-run", help="Compile and show the preflight; move nothing."),
    preview: Path | None = typer.Option(None, "--preview", help="With --dry-run: paint on a simulated arm "
                                        "built from the calibration and write the sheet to this PNG."),
    sim_errors: str | None = typer.Option(None, "--sim-errors", help="The preview arm's errors: 'typical' "
                                          "or simulator options like 'gain=1,1.05,0.95,1&tool_err=20'."),
    yes: bool = typer.Option(False, "--yes", "-y", help="Answer every prompt as done (scripted and "
                             "simulated runs: the simulator mixes the paints itself)."),
    camera: str | None = typer.Option(None, "--camera", help="Photograph the sheet after each pass: a "
                                      "webcam's index (0), a stream URL, or simcam://NAME for sim://NAME."),
    target: Path | None = typer.Option(None, "--target", help="With --camera: the photo to replan towards "
                                       "(default: the one the plan records)."),
    replan_every: int | None = typer.Option(None, "--replan-every", help="With --camera: paint in passes of "
                                            "N strokes and replan the rest from the photo after each "
                                            "(default a quarter of the plan; 0: photos only)."),
) -> None:
    """Paint a plan: preflight, mixing prompts, progress; Ctrl-C pauses at the next brush-up."""
    if port is None and not dry_run:
        raise typer.BadParameter("--port is required (see `brushbot robot ports`)", param_hint="--port")
    replan = replan_settings(strokes, camera, target, replan_every)
    job = _compiling(lambda: prepare(strokes, calibration, port or "-", compile_options(group, budget, replan)))
    job.journal.replan = replan
    preflight(job, port or "-")
    console.print(estimate_table(job))
    console.print(prompts_table(job))
    if dry_run:
        if preview is not None:
            from brushbot.robot.sim.preview import preview as paint_preview

            console.print(f"preview: {paint_preview(job, preview, sim_errors)} (what this arm would paint)")
        console.print("dry run: nothing moved")
        return
    if preview is not None:
        raise typer.BadParameter("--preview needs --dry-run", param_hint="--preview")
    if not job.calibrated and Path(port).exists() and not yes:  # a real port (a missing one fails below)
        try:
            ok = typer.confirm("No calibration is saved: paint with the built-in defaults "
                               "(the brush may miss the paper or press into it)?", default=False)
        except typer.Abort:
            ok = False
        if not ok:
            console.print("nothing moved: run `brushbot robot calibrate --port PORT` first")
            raise typer.Exit(2)
    _execute(job, port, resume=False, yes=yes, camera=camera)


def resume_cmd(
    port: str | None = typer.Option(None, "--port", help="Port to use (default: the job's)."),
    yes: bool = typer.Option(False, "--yes", "-y", help="Answer every prompt as done."),
    camera: str | None = typer.Option(None, "--camera", help="Camera to use (default: the job's)."),
) -> None:
    """Go on with the saved job where the arm last confirmed a move."""
    job = _compiling(reopen)
    j = job.journal
    if j.state == "done":
        console.print("the saved job is already finished")
        return
    console.print(f"resuming {j.strokes_path}: {job.strokes_done()} of {job.strokes_total} strokes done")
    _execute(job, port or j.port, resume=True, yes=yes, camera=camera or j.camera)
