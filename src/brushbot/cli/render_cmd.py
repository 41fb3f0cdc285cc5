"""`brushbot render`: strokes.json → PNG / GIF / SVG at any size."""

from __future__ import annotations

from pathlib import Path

import typer

from brushbot.cli.ui import console


def render(
    strokes: Path = typer.Argument(..., metavar="STROKES.JSON", help="A strokes.json file."),
    png: bool = typer.Option(False, "--png", metavar="", help="Write painting-<width>px.png (the default)."),
    gif: bool = typer.Option(False, "--gif", metavar="", help="Write painting-<width>px.gif (at most 512 px)."),
    svg: bool = typer.Option(False, "--svg", metavar="", help="Write painting.svg."),
    width: int = typer.Option(1024, "--width", min=16, max=8192, metavar="PX", help="Raster width in pixels."),
    upto: int = typer.Option(None, "--upto", min=0, metavar="N",
                             help="Only the first N strokes (the file name says so: ...-upto-N)."),
    output: Path = typer.Option(None, "-o", "--output", metavar="FOLDER",
                                show_default="the strokes file's folder", help="Output folder."),
    force: bool = typer.Option(False, "--force", "-f", metavar="", help="Replace files that exist."),
) -> None:
    """Render a strokes.json (PNG by default) from its exact geometry. The width is in each raster's
    file name, so a render never replaces painting.png; an existing file needs --force."""
    from brushbot.cli.outputs import fresh, output_folder
    from brushbot.core import strokes_file
    from brushbot.core.atomic import write_text
    from brushbot.core.image_io import save_png
    from brushbot.render.export import render_painting
    from brushbot.render.gif import write_gif
    from brushbot.render.svg import to_svg

    painting = strokes_file.load(strokes)
    if upto is not None:
        painting = painting.head(upto)
    if not (png or gif or svg):
        png = True
    folder = output_folder(output if output is not None else strokes.parent, strokes.stem)
    tail = f"-upto-{upto}" if upto is not None else ""
    gif_width = min(width, 512)
    targets = {
        "png": fresh(folder / f"painting-{width}px{tail}.png", force) if png else None,
        "gif": fresh(folder / f"painting-{gif_width}px{tail}.gif", force) if gif else None,
        "svg": fresh(folder / f"painting{tail}.svg", force) if svg else None,
    }  # all checked before anything is written
    folder.mkdir(parents=True, exist_ok=True)
    if targets["png"]:
        save_png(targets["png"], render_painting(painting, width))
    if targets["gif"]:
        write_gif(painting, targets["gif"], width_px=gif_width)
    if targets["svg"]:
        write_text(targets["svg"], to_svg(painting))
    written = [str(p) for p in targets.values() if p is not None]
    console.print(f"[green]wrote[/] {', '.join(written)} ({len(painting)} strokes)")


def register(app: typer.Typer) -> None:
    app.command("render")(render)
