"""`brushbot robot …`: paint a strokes plan with a TinkerKit Braccio (or the sim:// simulator)."""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable
from pathlib import Path
from types import FrameType

import numpy as np
import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn
from rich.table import Table

from brushbot.cli.robot_camera import camera_eye, markers_cmd, replan_settings, stroke_test_cmd
from brushbot.cli.robot_console import ConsoleUI, console, fmt_time, swatch
from brushbot.core.errors import FormatError
from brushbot.robot import brush_check
from brushbot.robot import calibration as calib
from brushbot.robot.compiler import CompileOptions
from brushbot.robot.errors import DeviceError, UnreachableError
from brushbot.robot.estimate import SPLIT
from brushbot.robot.job import Job, connect, prepare, reopen
from brushbot.robot.passes import prompt_text
from brushbot.robot.runner import Paused

robot_app = typer.Typer(help="Paint with a TinkerKit Braccio robot arm (or the simulator: --port sim://).",
                        no_args_is_help=True)
RESUME_HINT = "resume with: brushbot robot resume"
EXIT_INTERRUPTED = 130


def register(app: typer.Typer) -> None:
    app.add_typer(robot_app, name="robot")


robot_app.command("markers")(markers_cmd)
robot_app.command("stroke-test")(stroke_test_cmd)


# --- ports ---------------------------------------------------------------------------------------
@robot_app.command("ports")
def ports_cmd() -> None:
    """List serial ports, with VID:PID and a hint where the board looks like an Arduino."""
    from brushbot.robot.transport import ports

    found = ports()
    if not found:
        console.print("no serial ports found (is the arm plugged in? the simulator is --port sim://)")
        return
    t = Table("port", "VID:PID", "description", "hint")
    for p in found:
        t.add_row(p.device, p.vid_pid, p.description, p.hint)
    console.print(t)


# --- flash ---------------------------------------------------------------------------------------
@robot_app.command("flash")
def flash_cmd(
    port: str = typer.Option(..., "--port", help="The Uno's serial port (see `brushbot robot ports`)."),
    hex_file: Path | None = typer.Option(None, "--hex", help="Firmware to write (default: the bundled one)."),
    print_only: bool = typer.Option(False, "--print", help="Print the avrdude command; write nothing."),
) -> None:
    """Write the brushbot firmware to the Uno with avrdude (the prebuilt .hex in the package)."""
    from brushbot.robot import flash

    path = hex_file or flash.firmware_hex()
    if print_only:
        console.print(" ".join(flash.avrdude_command(port, path)), soft_wrap=True)
        return
    flash.flash(port, path)
    console.print(f"flashed {path.name} to {port}; check it with `brushbot robot calibrate --port {port}`")


# --- estimate ----------------------------------------------------------------------------------
def _options(group: int, budget: float | None, replan: dict | None = None) -> CompileOptions:
    if group < 1:
        raise typer.BadParameter("--group must be at least 1")
    return CompileOptions(window=group, paint_budget_mm=budget, pass_strokes=replan["every"] if replan else 0)


def _estimate_table(job: Job) -> Table:
    e, plan = job.est, job.plan
    t = Table("colour", "", "share", "paint", "strokes", "dips", "cleans", title="per colour")
    for c in sorted(e.strokes_per_color):
        t.add_row(plan.colors[c], swatch(plan.colors[c]), f"{plan.shares[c]:.0%}", f"{plan.ml.get(c, 0):.0f} ml",
                  str(e.strokes_per_color[c]), str(e.dips.get(c, 0)), str(e.cleans.get(c, 0)))
    return t


def _prompts_table(job: Job) -> Table:
    """Every prompt of the job, in order, announced before anything moves."""
    t = Table("#", "before stroke", "you will be asked to", title="prompts")
    done = 0
    for k, u in enumerate(job.plan.units):
        done += u.kind == "stroke"
        p = job.plan.prompts.get(k)
        if p is not None:
            t.add_row(str(len(t.rows) + 1), str(done + 1), prompt_text(job.plan, p))
    return t


def _preflight(job: Job, port: str) -> None:
    e, p, cal = job.est, job.painting, job.cal
    t = Table(show_header=False, title="preflight")
    t.add_row("strokes", f"{e.strokes} ({e.paint_mm / 1000:.1f} m of paint)")
    t.add_row("canvas", f"{p.canvas.width_mm:.0f} × {p.canvas.height_mm:.0f} mm on a "
              f"{cal.paper.width_mm:.0f} × {cal.paper.height_mm:.0f} mm sheet")
    n_col = len(e.strokes_per_color)
    t.add_row("colours / pots", f"{n_col} / {len(cal.pots)}")
    t.add_row("mixing prompts", f"{e.prompts}: {e.mixes} paints mixed once each" + (
        f", {e.restores} set-aside pots put back (more colours than pots)" if e.restores else ""))
    per_brush = ", ".join(f"{n} × {w:g} mm" for w, n in sorted(e.strokes_per_brush.items(), reverse=True))
    t.add_row("brushes", f"{per_brush} ({e.brush_changes} brush changes); the set: "
              f"{', '.join(f'{b.width_mm:g} mm (tool {b.tool_mm:.0f} mm)' for b in job.plan.brushes)}")
    t.add_row("dips / cleans", f"{sum(e.dips.values())} / {sum(e.cleans.values())} "
              f"({sum(e.cleans.values()) / max(e.strokes, 1):.2f} cleans a stroke)")
    pace = e.strokes / max(e.total_s / 60, 1e-9)
    t.add_row("estimated time", f"{fmt_time(e.total_s)} of arm time ({pace:.1f} strokes/min; "
              f"{fmt_time(e.link_s)} of it serial round trips) + about "
              f"{fmt_time(e.human_s)} at prompts")
    t.add_row("arm time split", " · ".join(f"{k} {fmt_time(e.split_s.get(k, 0.0))}" for k in SPLIT))
    t.add_row("port", port)
    t.add_row("calibration", str(calib.default_path()) if job.calibrated else
              "[yellow]built-in defaults (run `brushbot robot calibrate`)[/]")
    t.add_row("all points reachable", "yes")
    console.print(t)


@robot_app.command("estimate")
def estimate_cmd(
    strokes: Path = typer.Argument(..., help="strokes.json to paint."),
    calibration: Path | None = typer.Option(None, "--calibration", help="Calibration JSON (default: saved)."),
    group: int = typer.Option(1, "--group", help="Reorder by colour within windows of N strokes."),
    budget: float | None = typer.Option(None, "--budget", help="Paint budget in mm between dips."),
) -> None:
    """Time, dips and cleans per colour for a plan, without touching the arm."""
    job = prepare(strokes, calibration, "-", _options(group, budget), journal_path="/dev/null", brush=False)
    _preflight(job, "-")
    console.print(_estimate_table(job))
    console.print(_prompts_table(job))
    try:
        brush_check.check_brush(job.painting, job.cal)
    except UnreachableError as exc:
        console.print(f"[yellow]warning: {exc}[/]", soft_wrap=True)


# --- run / resume ------------------------------------------------------------------------------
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


@robot_app.command("run")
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
    job = _compiling(lambda: prepare(strokes, calibration, port or "-", _options(group, budget, replan)))
    job.journal.replan = replan
    _preflight(job, port or "-")
    console.print(_estimate_table(job))
    console.print(_prompts_table(job))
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


@robot_app.command("resume")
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


# --- calibrate ---------------------------------------------------------------------------------
def _sheet_size(text: str | None) -> tuple[float, float] | None:
    if text is None:
        return None
    try:
        w, h = (float(v) for v in text.lower().split("x"))
    except ValueError:
        raise typer.BadParameter("--sheet must look like 297x210 (mm)") from None
    if not (20 <= w <= 1000 and 20 <= h <= 1000):
        raise typer.BadParameter("--sheet sides must be 20..1000 mm")
    return (w, h)


def _read_key() -> str:
    """One key press (a line's first character when stdin is not a terminal)."""
    return typer.getchar() if sys.stdin.isatty() else (sys.stdin.read(1) or "Q")


@robot_app.command("calibrate")
def calibrate_cmd(
    port: str = typer.Option(..., "--port", help="Serial port or URL of the arm."),
    calibration: Path | None = typer.Option(None, "--calibration", help="File to update (default: saved)."),
    sheet: str | None = typer.Option(None, "--sheet", help="Sheet size WxH in mm, for the touched marks "
                                     "(default: the calibrated sheet's)."),
    fresh: bool = typer.Option(False, "--fresh", help="Start over from the built-in defaults, "
                               "ignoring what is saved (q saves over it)."),
) -> None:
    """Jog the brush with keys, touch marks on the sheet (then F fits tool, joints and heights),
    mark pots, water, towel and park. Ctrl-C parks the arm and quits without saving (exit 130)."""
    from brushbot.robot.calibrate import HELP, Calibrator, pattern_strokes
    from brushbot.robot.sim.tip_view import tip_against_marks

    sheet_mm = _sheet_size(sheet)
    cal = _start_calibration(calibration, fresh)
    link = connect(port)
    world = getattr(link.ser, "entry", {}).get("world")
    c: Calibrator | None = None
    interrupted = False
    try:
        c = Calibrator(cal, link, sheet_mm)
        console.print(HELP)
        console.print(c.where())
        while not c.done:
            k = _read_key()
            console.print(c.edit(typer.prompt("setting and value")) if k == "E" else c.key(k))
            if world is not None:  # the simulator: show what the user's eyes would see
                console.print(f"[dim]{tip_against_marks(world)}[/]")
            if c.pattern:
                c.pattern = False
                try:
                    _paint_pattern(c.cal, link, pattern_strokes(c.cal.paper))
                except UnreachableError as exc:  # keep the marks made so far
                    console.print(f"[red]{exc}[/]")
                c.goto(c.tip)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        try:
            if c is not None:
                console.print(c.finish())
        finally:
            link.ser.close()
    if interrupted:
        console.print("stopped by Ctrl-C: calibration not saved")
        raise typer.Exit(EXIT_INTERRUPTED)
    if c is not None and c.save:
        console.print(f"saved {calib.save(c.cal, calibration)}")


def _start_calibration(path: Path | None, fresh: bool) -> calib.Calibration:
    """What calibrating starts from: the saved calibration, or the defaults when asked to start
    over or when the saved one cannot be read (calibrating is how a user repairs it)."""
    if fresh:
        return calib.Calibration()
    try:
        return calib.load(path)
    except FormatError as exc:
        console.print(f"[yellow]the saved calibration cannot be used ({exc}); starting from the built-in "
                      "defaults (q saves over it)[/]")
        return calib.Calibration()


def _paint_pattern(cal: calib.Calibration, link: object, ctrl_mm: np.ndarray) -> None:
    from brushbot.core.brush import Brush, Canvas
    from brushbot.core.painting import Painting
    from brushbot.robot.compiler import compile_plan
    from brushbot.robot.link_timing import step_times

    w, h = cal.paper.width_mm, cal.paper.height_mm
    p = Painting.from_arrays(Canvas(w, h / w), Brush(width=2.0 / w, max_length=100.0 / w),
                             ctrl_mm / w, np.zeros((len(ctrl_mm), 3)), color=np.zeros(len(ctrl_mm), int))
    plan = compile_plan(p, cal)
    times = step_times(plan)
    for k, s in enumerate(plan.steps):
        if s.kind != "prompt":
            link.move(tuple(plan.servo[k]), s.speed, float(times[k]))  # type: ignore[attr-defined]
