"""`brushbot mask`: see which parts of a photo the content-masked losses weight most."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import typer
from PIL import Image
from rich.console import Console

from brushbot.core.atomic import atomic_path
from brushbot.core.image_io import load_image, save_png

console = Console(highlight=False)


def mask_command(
    photo: Path = typer.Argument(..., metavar="PHOTO", help="The photo to mask."),
    output: Path = typer.Option(None, "-o", "--output", metavar="FILE.png", show_default="./<photo name>/mask.png",
                                help="PNG to write: the photo, the mask over it as a heat map, and a legend."),
    mask: Path | None = typer.Option(None, "--mask", metavar="IMAGE",
                                     help="Show this user-painted mask (white = important) instead of computing "
                                          "one (`paint --mask` weights its black part 0.25, not 0)."),
    width: int = typer.Option(128, "--width", min=8, max=4096, metavar="PX",
                              help="Canvas width in pixels the mask is made for (the painter's canvas)."),
    raw: Path | None = typer.Option(None, "--raw", metavar="FILE.png",
                                    help="Also write the mask itself as a grey PNG at the canvas size, reusable "
                                         "with --mask."),
) -> None:
    """Show the content mask (ImageNet VGG-16 layer 17, as in the paper): the photo beside the mask
    laid over it as a heat map, with its legend (1 = weighted most)."""
    from brushbot.cli.outputs import output_folder
    from brushbot.perception.content_mask import content_mask, load_mask_image
    from brushbot.perception.mask_view import mask_sheet, mask_size, mask_to_uint8

    if output is None:
        output = output_folder(None, photo.stem) / "mask.png"
    image = load_image(photo)
    size = mask_size(image.shape[:2], width)
    m = load_mask_image(mask, size) if mask is not None else content_mask(image, size)
    output.parent.mkdir(parents=True, exist_ok=True)
    save_png(output, mask_sheet(image, m))
    console.print(f"wrote {output} ({'your mask' if mask else 'content mask'} over {photo.name}, "
                  f"canvas {size[1]}×{size[0]} px; mean weight {float(np.mean(m)):.2f}, "
                  f"{float(np.mean(m > 0.5)):.0%} of the canvas above 0.5)")
    if raw is not None:
        with atomic_path(raw, suffix=".png") as tmp:
            Image.fromarray(mask_to_uint8(m)).save(tmp, format="PNG")
        console.print(f"wrote {raw} (grey mask, use with --mask)")


def register(app: typer.Typer) -> None:
    app.command("mask")(mask_command)
