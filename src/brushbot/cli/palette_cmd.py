"""`brushbot palette`: the paints to mix — a painting's own (from its strokes.json), or the ones
`brushbot paint` would start from for a photo — with swatches, shares, amounts and a recipe."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import typer
from rich.table import Table

from brushbot.cli.ui import console, out, swatch

#: Wet film a brush stroke lays (mm): about 1 ml per 100 cm².
FILM_MM = 0.1
#: Canvas areas of strokes a default painting lays (measured: 4.99 on the example portrait, its
#: whole pass 2.84), for a photo's palette, whose painting is not planned yet.
LAID_AREAS = 5.0


def palette(
    source: Path = typer.Argument(..., metavar="PHOTO|STROKES.JSON",
                                  help="A painting's strokes.json (its exact paints) or a photo (the paints "
                                       "`brushbot paint` would choose for it)."),
    k: int = typer.Option(10, "-k", "--colors", min=1, max=64, metavar="K", help="Photo: number of paints."),
    output: Path = typer.Option(None, "-o", "--output", metavar="FOLDER",
                                show_default="the painting's folder, or ./<photo name>/",
                                help="Where palette.json and palette.png go."),
    size: int = typer.Option(512, "--size", min=16, max=4096, metavar="PX",
                             help="Photo: working width in pixels (as `brushbot paint --size`)."),
    width_mm: float = typer.Option(200.0, "--width-mm", min=1.0, metavar="MM",
                                   help="Photo: canvas width, for the amounts."),
    seed: int = typer.Option(0, "--seed", metavar="N", help="Photo: seed for k-means (as `brushbot paint --seed`)."),
    force: bool = typer.Option(False, "--force", "-f", metavar="", help="Replace palette files that exist."),
) -> None:
    """Show the paints to mix, each with its swatch, share, amount in ml and a recipe from a few
    tubes; write palette.json and palette.png."""
    from brushbot.cli.outputs import fresh, output_folder
    from brushbot.core.atomic import write_text
    from brushbot.core.image_io import save_png
    from brushbot.core.mixing import mixing_hints
    from brushbot.core.palette import swatch_image

    if source.suffix.lower() == ".json":
        pal, ml, what = _painting_paints(source)
        folder = output_folder(output if output is not None else source.parent, source.stem)
    else:
        pal, ml, what = _photo_paints(source, k, size, width_mm, seed)
        folder = output_folder(output, source.stem)
    targets = fresh(folder / "palette.json", force), fresh(folder / "palette.png", force)
    hints = mixing_hints(np.array([p.rgb for p in pal]))
    doc = {"format": "brushbot.palette", "version": 1, "source": source.name, "of": what,
           "colors": [{"hex": p.hex, "lab": [round(v, 3) for v in p.lab or ()], "share": round(p.share, 5),
                       "ml": round(m, 1), "mix": str(h), "mix_delta_e": round(h.delta_e, 1)}
                      for p, m, h in zip(pal, ml, hints, strict=True)]}
    folder.mkdir(parents=True, exist_ok=True)
    write_text(targets[0], json.dumps(doc, indent=1) + "\n")
    save_png(targets[1], swatch_image(pal, 96))
    table = Table(title=f"paints of {source.name} ({what}, {len(pal)} paints)")
    for col in ("", "#", "hex", "share", "ml", "mix (tubes, parts)", "ΔE"):
        table.add_column(col, justify="left" if col in ("", "hex", "mix (tubes, parts)") else "right")
    for i, (p, m, h) in enumerate(zip(pal, ml, hints, strict=True), start=1):
        table.add_row(swatch(p.hex), str(i), p.hex, f"{p.share * 100:.1f} %", f"{m:.1f}", str(h), f"{h.delta_e:.1f}")
    out.print(table)
    console.print(f"[green]wrote[/] {targets[0]}, {targets[1]}")


def _painting_paints(path: Path) -> tuple[list, list[float], str]:
    """A painting's own paints, with the paint each lays (its strokes' area × the film)."""
    from brushbot.core import strokes_file
    from brushbot.core.errors import InputError
    from brushbot.render.palette_fit import stroke_area

    painting = strokes_file.load(path)
    if not painting.palette:
        raise InputError(f"{path} is painted in continuous colour (no paints); paint it with -k K")
    area_mm2 = np.bincount(painting.color[painting.color >= 0], weights=stroke_area(painting)[painting.color >= 0],
                           minlength=len(painting.palette)) * painting.canvas.width_mm ** 2
    return painting.palette, [float(a * FILM_MM / 1000.0) for a in area_mm2], "the painting"


def _photo_paints(photo: Path, k: int, size: int, width_mm: float, seed: int) -> tuple[list, list[float], str]:
    """The paints `brushbot paint` chooses for a photo before planning; amounts for a default painting."""
    from brushbot.core.image_io import load_image, resize_to_width
    from brushbot.core.palette import photo_paints

    image = resize_to_width(load_image(photo), size)
    pal = photo_paints(image, k, seed=seed)
    h, w = image.shape[:2]
    laid_mm2 = width_mm * width_mm * h / w * LAID_AREAS
    return pal, [p.share * laid_mm2 * FILM_MM / 1000.0 for p in pal], "chosen from the photo"


def register(app: typer.Typer) -> None:
    app.command("palette")(palette)
