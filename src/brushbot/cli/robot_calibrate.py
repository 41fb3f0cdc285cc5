"""`brushbot robot calibrate`: jog the brush with keys, touch marks, fit, save."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import typer

from brushbot.cli.errors import EXIT_INTERRUPTED
from brushbot.cli.robot_console import console
from brushbot.core.errors import FormatError
from brushbot.robot import calibration as calib
from brushbot.robot.errors import UnreachableError
from brushbot.robot.job import connect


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
    from brushbot.robot.calibration_run import HELP, Calibrator, pattern_strokes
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
