"""`brushbot robot estimate`, and the preflight tables `robot run` shows before anything moves."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.table import Table

from brushbot.cli.robot_console import console, fmt_time, swatch
from brushbot.robot import brush_check
from brushbot.robot import calibration as calib
from brushbot.robot.compiler import CompileOptions
from brushbot.robot.errors import UnreachableError
from brushbot.robot.estimate import SPLIT
from brushbot.robot.job import Job, prepare
from brushbot.robot.passes import prompt_text


def compile_options(group: int, budget: float | None, replan: dict | None = None) -> CompileOptions:
    if group < 1:
        raise typer.BadParameter("--group must be at least 1")
    return CompileOptions(window=group, paint_budget_mm=budget, pass_strokes=replan["every"] if replan else 0)


def estimate_table(job: Job) -> Table:
    e, plan = job.est, job.plan
    t = Table("colour", "", "share", "paint", "strokes", "dips", "cleans", title="per colour")
    for c in sorted(e.strokes_per_color):
        t.add_row(plan.colors[c], swatch(plan.colors[c]), f"{plan.shares[c]:.0%}", f"{plan.ml.get(c, 0):.0f} ml",
                  str(e.strokes_per_color[c]), str(e.dips.get(c, 0)), str(e.cleans.get(c, 0)))
    return t


def prompts_table(job: Job) -> Table:
    """Every prompt of the job, in order, announced before anything moves."""
    t = Table("#", "before stroke", "you will be asked to", title="prompts")
    done = 0
    for k, u in enumerate(job.plan.units):
        done += u.kind == "stroke"
        p = job.plan.prompts.get(k)
        if p is not None:
            t.add_row(str(len(t.rows) + 1), str(done + 1), prompt_text(job.plan, p))
    return t


def preflight(job: Job, port: str) -> None:
    e, p, cal = job.est, job.painting, job.cal
    t = Table(show_header=False, title="preflight")
    t.add_row("strokes", f"{e.strokes} ({e.paint_mm / 1000:.1f} m of paint)")
    t.add_row("canvas", f"{p.canvas.width_mm:.0f} × {p.canvas.height_mm:.0f} mm on a "
              f"{cal.paper.width_mm:.0f} × {cal.paper.height_mm:.0f} mm sheet")
    n_col = len(e.strokes_per_color)
    t.add_row("colours / pots", f"{n_col} / {len(cal.pots)}")
    t.add_row("mixing prompts", f"{e.prompts} at {e.stops} stops: {e.mixes} paints mixed once each" + (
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


def estimate_cmd(
    strokes: Path = typer.Argument(..., help="strokes.json to paint."),
    calibration: Path | None = typer.Option(None, "--calibration", help="Calibration JSON (default: saved)."),
    group: int = typer.Option(1, "--group", help="Reorder by colour within windows of N strokes."),
    budget: float | None = typer.Option(None, "--budget", help="Paint budget in mm between dips."),
) -> None:
    """Time, dips and cleans per colour for a plan, without touching the arm."""
    job = prepare(strokes, calibration, "-", compile_options(group, budget), journal_path="/dev/null", brush=False)
    preflight(job, "-")
    console.print(estimate_table(job))
    console.print(prompts_table(job))
    try:
        brush_check.check_brush(job.painting, job.cal)
    except UnreachableError as exc:
        console.print(f"[yellow]warning: {exc}[/]", soft_wrap=True)
