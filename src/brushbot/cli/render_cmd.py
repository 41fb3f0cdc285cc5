"""`brushbot render`: strokes.json → PNG / GIF / SVG at any size."""

from __future__ import annotations

from pathlib import Path

import typer

from brushbot.cli.ui import console


def render(
    strokes: Path = typer.Argument(..., help="A strokes.json file."),
    png: bool = typer.Option(False, "--png", help="Write painting.png."),
    gif: bool = typer.Option(False, "--gif", help="Write painting.gif."),
    svg: bool = typer.Option(False, "--svg", help="Write painting.svg."),
    width: int = typer.Option(1024, "--width", min=16, max=8192, help="Raster width in pixels."),
    upto: int = typer.Option(None, "--upto", min=0, help="Only the first N strokes."),
    output: Path = typer.Option(None, "-o", "--output", help="Output folder [default: next to the file]."),
) -> None:
    """Render a strokes.json (PNG by default) from its exact geometry."""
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
    folder = output or strokes.parent
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    if png:
        save_png(folder / "painting.png", render_painting(painting, width))
        written.append("painting.png")
    if gif:
        write_gif(painting, folder / "painting.gif", width_px=min(width, 512))
        written.append("painting.gif")
    if svg:
        write_text(folder / "painting.svg", to_svg(painting))
        written.append("painting.svg")
    console.print(f"[green]wrote[/] {', '.join(str(folder / w) for w in written)} ({len(painting)} strokes)")


def register(app: typer.Typer) -> None:
    app.command("render")(render)
