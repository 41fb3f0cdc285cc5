"""`brushbot paint`: photo → strokes.json + painting.png (+ GIF, SVG).

Its options are the fields of ``paint_job.OPTIONS`` (defaults and help there); the command adds
where the files go and how the summary is printed."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.table import Table

from brushbot import paint_job
from brushbot.cli.config_options import config_command, given, options_from
from brushbot.cli.ui import console, out, progress_bar
from brushbot.render.files import Written


@options_from(*paint_job.OPTIONS, given_only=True)
def paint(
    photo: Path = typer.Argument(..., metavar="PHOTO", help="The photo to paint (PNG, JPEG, ...)."),
    output: Path = typer.Option(None, "-o", "--output", metavar="FOLDER", show_default="./<photo name>/",
                                help="Output folder (created; an existing file there is an error)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", metavar="", help="No progress bar and no summary."),
    as_json: bool = typer.Option(False, "--json", metavar="",
                                 help="Print the summary as one JSON object on stdout (instead of the table)."),
    **options,
) -> None:
    """Paint PHOTO: plan brush strokes and write strokes.json and painting.png into ./<photo name>/."""
    from brushbot.cli.outputs import output_folder

    folder = output_folder(output, photo.stem)  # checked before any work
    job = paint_job.prepare(photo, **given(options))
    for_arm = " for the arm" if job.arm is not None else ""
    with progress_bar(f"painting {photo.name}{for_arm}", disable=quiet) as update:
        painted = paint_job.paint(job, progress=update)
        update(len(painted.result.painting), len(painted.result.painting))  # the bar ends at the strokes written
    written = paint_job.write(job, painted, folder)
    summary = _summary(job, painted, written, folder)
    if as_json:
        typer.echo(json.dumps(summary))
    elif not quiet:
        _print_table(summary)
        console.print(f"[green]wrote[/] {folder}")


def _summary(job: paint_job.PaintJob, painted: paint_job.Painted, written: Written, folder: Path) -> dict:
    """What was painted, from the painting itself: its stroke counts are those in strokes.json."""
    p, result = painted.result.painting, painted.result
    meta = p.meta
    summary = {
        "folder": str(folder), "files": written.files, "planner": job.planner.name, "reward": job.planner.reward,
        "samples": job.meta.get("samples", 1),
        "strokes": len(p), "strokes_whole": int(meta.get("strokes_whole", len(p))),
        "tiles": int(meta.get("tiles", 0)), "strokes_per_tile": int(meta.get("strokes_per_tile", 0)),
        "paints": len(p.palette), "canvas_mm": [round(p.canvas.width_mm, 3), round(p.canvas.height_mm, 3)],
        "seconds": round(result.seconds, 3), "mse": round(written.mse, 6),
    }
    if painted.arm is not None:
        e = painted.arm.estimate
        summary["arm"] = {"minutes": painted.arm.budget.minutes, "job_s": round(e.job_s), "arm_s": round(e.total_s),
                          "strokes_per_brush": {f"{w:g}": n for w, n in sorted(e.strokes_per_brush.items(),
                                                                               reverse=True)},
                          "cleans_per_stroke": round(sum(e.cleans.values()) / max(e.strokes, 1), 3),
                          "prompts": e.prompts + e.brush_changes}
    return summary


def _print_table(s: dict) -> None:
    table = Table(title=f"brushbot paint → {s['folder']}", show_header=False)
    table.add_row("planner", s["planner"] + (f" ({s['reward']})" if s["reward"] else "")
                  + (f", best of {s['samples']} per bundle" if s["samples"] > 1 else ""))
    detail = ""
    if s["tiles"]:
        detail = f" = {s['strokes_whole']} whole + {s['tiles']} tiles × {s['strokes_per_tile']}"
    table.add_row("strokes", f"{s['strokes']}{detail}")
    table.add_row("paints", str(s["paints"]) if s["paints"] else "continuous colour")
    table.add_row("canvas", f"{s['canvas_mm'][0]:.0f} × {s['canvas_mm'][1]:.0f} mm")
    table.add_row("seconds", f"{s['seconds']:.2f}")
    table.add_row("MSE", f"{s['mse']:.5f}")
    if "arm" in s:
        a = s["arm"]
        table.add_row("brushes", ", ".join(f"{n} × {w} mm" for w, n in a["strokes_per_brush"].items()))
        table.add_row("arm job", f"{a['job_s'] // 60} min {a['job_s'] % 60:02d} s of {a['minutes']:g} min "
                                 f"(arm {a['arm_s'] // 60} min, the rest at {a['prompts']} prompts); "
                                 f"{a['cleans_per_stroke']:.2f} cleans a stroke")
        table.add_row("next", f"brushbot robot run {Path(s['folder']) / 'strokes.json'}")
    table.add_row("files", ", ".join(s["files"]))
    out.print(table)


def register(app: typer.Typer) -> None:
    app.command("paint", cls=config_command(paint))(paint)
