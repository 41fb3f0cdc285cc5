"""`brushbot palette`: the paints to mix for a photo."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.table import Table

from brushbot.cli.ui import console, out, swatch


def palette(
    photo: Path = typer.Argument(..., help="The photo."),
    k: int = typer.Option(10, "-k", "--colors", min=1, max=64, help="Number of paints."),
    output: Path = typer.Option(None, "-o", "--output", help="Output folder [default: <photo>-palette]."),
    size: int = typer.Option(256, "--size", min=16, max=4096, help="Working width in pixels."),
    seed: int = typer.Option(0, "--seed", help="Seed for k-means (same seed, same palette)."),
) -> None:
    """Find the K paints that best cover PHOTO (k-means in CIE Lab); write a swatch PNG and JSON."""
    from brushbot.core.atomic import write_text
    from brushbot.core.image_io import load_image, resize_to_width, save_png
    from brushbot.core.palette import extract_palette, swatch_image

    image = resize_to_width(load_image(photo), size)
    pal = extract_palette(image, k, seed=seed)
    folder = output or photo.with_name(f"{photo.stem}-palette")
    folder.mkdir(parents=True, exist_ok=True)
    doc = {"format": "brushbot.palette", "version": 1, "source": photo.name, "k": k, "seed": seed,
           "colors": [{"hex": p.hex, "lab": [round(v, 3) for v in p.lab or ()], "share": round(p.share, 5)}
                      for p in pal]}
    write_text(folder / "palette.json", json.dumps(doc, indent=1) + "\n")
    save_png(folder / "palette.png", swatch_image(pal, 96))
    table = Table(title=f"palette of {photo.name} (k = {len(pal)})")
    for col in ("", "#", "hex", "L*", "a*", "b*", "share"):
        table.add_column(col, justify="right" if col not in ("", "hex") else "left")
    for i, p in enumerate(pal, start=1):
        lab = p.lab or (0.0, 0.0, 0.0)
        table.add_row(swatch(p.hex), str(i), p.hex, f"{lab[0]:.1f}", f"{lab[1]:.1f}", f"{lab[2]:.1f}",
                      f"{p.share * 100:.1f} %")
    out.print(table)
    console.print(f"[green]wrote[/] {folder / 'palette.json'}, {folder / 'palette.png'}")


def register(app: typer.Typer) -> None:
    app.command("palette")(palette)
