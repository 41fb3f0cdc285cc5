"""`brushbot robot markers` and the camera of `robot run --camera`: the printable marker page, and
the per-pass photo log that reports each pass on the terminal."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import typer
from PIL import Image

from brushbot.cli.robot_console import console
from brushbot.core.atomic import atomic_path
from brushbot.robot.camera.markers import MarkerLayout, printable_page
from brushbot.robot.job import Job

#: The marker page's resolution: 300 dpi.
PAGE_PX_PER_MM = 300 / 25.4


def pass_logger(spec: str | None, job: Job) -> Callable[[int], object] | None:
    """The runner's after-pass hook for camera ``spec`` (None: no camera); opens the camera now, so a
    wrong one fails before anything moves."""
    if spec is None:
        return None
    from brushbot.robot.camera.pass_log import PassLog
    from brushbot.robot.camera.source import open_camera

    log = PassLog(open_camera(spec), job.plan, job.painting, job.cal, job.journal)

    def after(done: int) -> None:
        e = log(done)
        if e is None:
            return
        seen = f"mse {e['mse']:.4f} against the plan" if "mse" in e else e["error"]
        console.print(f"photo after {e['strokes']} strokes: {seen} ({e['photo']})")

    return after


def markers_cmd(
    out: Path = typer.Argument(..., help="PNG to write (300 dpi, A4): print it at 100 %."),
) -> None:
    """Write the page of ArUco markers to print, cut out and tape around the sheet."""
    if out.suffix.lower() != ".png":
        raise typer.BadParameter("the marker page is written as PNG (name it *.png)", param_hint="OUT")
    layout = MarkerLayout()
    page = printable_page(layout, PAGE_PX_PER_MM)
    with atomic_path(out) as tmp:
        Image.fromarray(page).save(tmp, dpi=(300, 300))
    console.print(f"wrote {out}: 8 markers, black squares {layout.marker_mm:g} mm; tape each "
                  f"{layout.gap_mm:g} mm outside the sheet's corner or edge it is labelled with")
