"""`brushbot paint`: photo → strokes.json + painting.png (+ GIF, SVG)."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.table import Table

from brushbot.cli.ui import console, out, progress_bar


def paint(
    photo: Path = typer.Argument(..., help="The photo to paint."),
    output: Path = typer.Option(None, "-o", "--output", help="Output folder [default: <photo>-painting]."),
    strokes: int = typer.Option(200, "--strokes", "-n", min=0, help="Strokes on the whole canvas."),
    tiles: int = typer.Option(None, "--tiles", "-t", min=1,
                              help="Tiles across the width for a finer pass (1 = none) "
                                   "[default: 5 for greedy and policy (the paper's 125 + 25 × 125), 1 for search]."),
    tile_strokes: int = typer.Option(125, "--tile-strokes", min=0, help="Strokes per tile."),
    colors: int = typer.Option(10, "--colors", "-k", min=0, max=64, help="Palette size (0 = continuous colour)."),
    planner: str = typer.Option(None, "--planner",
                                help="greedy (closed-form strokes refined by exact scores; no training), policy "
                                     "(a trained network) or search (many random candidates per stroke; slow) "
                                     "[default: policy when --policy is given, else greedy]."),
    policy: str = typer.Option(None, "--policy", help="Policy planner: bundled policy name or a policy .pt file "
                                                      "[default: cm-l1]."),
    reward: str = typer.Option(None, "--reward", help="Greedy and search planners' loss: l2, l1, cm-l2, cm-l1 "
                                                      "[default: cm-l1 for greedy, l2 for search]."),
    mask: Path = typer.Option(None, "--mask", help="Your own content mask image (white = important)."),
    size: int = typer.Option(512, "--size", min=32, max=4096, help="Working width of the photo in pixels."),
    width_mm: float = typer.Option(200.0, "--width-mm", min=1.0, help="Physical canvas width."),
    gif: bool = typer.Option(False, "--gif", help="Also write painting.gif (the stroke sequence)."),
    svg: bool = typer.Option(False, "--svg", help="Also write painting.svg (one layer per colour)."),
    png_width: int = typer.Option(1024, "--png-width", min=16, max=8192, help="Width of painting.png."),
    samples: int = typer.Option(1, "--samples", min=1, max=64,
                                help="Greedy and policy planners: paint each bundle of strokes this many ways "
                                     "and keep the best (slower, closer to the photo)."),
    late_bundle: int = typer.Option(None, "--late-bundle", min=1, max=40,
                                    help="Greedy and policy planners: strokes placed together per step from "
                                         "stroke 80 of 200 on [default: 20; the policies were trained with 5]."),
    middle_bundle: int = typer.Option(None, "--middle-bundle", min=1, max=40,
                                      help="Greedy and policy planners: strokes placed together per step from "
                                           "stroke 30 until the late bundles [default: 10; 5 paints the middle "
                                           "of a painting closer, in more steps]."),
    exact: bool = typer.Option(True, "--exact/--no-exact",
                               help="Greedy and refined policies: from stroke 50 on, score each stroke's nearby "
                                    "variants exactly on the canvas and keep the best (closer; --no-exact is faster)."),
    seed: int = typer.Option(0, "--seed", help="Random seed (planner choices, palette)."),
) -> None:
    """Paint PHOTO: plan brush strokes and write strokes.json and painting.png."""
    from brushbot.core import strokes_file
    from brushbot.core.atomic import write_text
    from brushbot.core.errors import InputError
    from brushbot.core.image_io import read_photo, save_png
    from brushbot.painter import PaintOptions, paint_image, rendered_mse, source_meta
    from brushbot.planners.bundles import BundleSettings
    from brushbot.planners.masking import user_mask
    from brushbot.planners.registry import make_planner
    from brushbot.render.export import render_painting
    from brushbot.render.gif import write_gif
    from brushbot.render.svg import to_svg

    planner = planner or ("policy" if policy is not None else "greedy")
    if policy is not None and planner != "policy":
        raise InputError(f"--policy applies to the policy planner, not --planner {planner}")
    if samples > 1 and planner == "search":
        raise InputError("--samples applies to the greedy and policy planners (the search planner already picks the "
                         "best of many candidates per stroke)")
    if (late_bundle is not None or middle_bundle is not None) and planner == "search":
        raise InputError("--late-bundle and --middle-bundle apply to the greedy and policy planners")
    given = {"late_bundle": late_bundle, "middle_bundle": middle_bundle}
    bundles = BundleSettings(samples=samples, exact=exact, **{k: v for k, v in given.items() if v is not None})
    plan = make_planner(planner, reward=reward, policy=policy, seed=seed, bundles=bundles)
    tiles = tiles if tiles is not None else (1 if planner == "search" else 5)
    opts = PaintOptions(strokes=strokes, tiles=tiles, tile_strokes=tile_strokes, colors=colors, size=size,
                        width_mm=width_mm, seed=seed)
    reward_name = plan.reward
    # A user mask is read at the working size; its aspect is that of the photo.
    source = read_photo(photo)  # read and decoded once, hashed from the same bytes
    image = source.image
    h0, w0 = image.shape[:2]
    own_mask = user_mask(mask, (max(1, round(size * h0 / w0)), size)) if mask is not None else None
    folder = output or photo.with_name(f"{photo.stem}-painting")
    with progress_bar(f"painting {photo.name}") as update:
        result = paint_image(image, plan, opts, mask=own_mask, progress=update,
                             meta={**source_meta(source), "reward": reward_name,
                                   "policy": plan.policy_name if planner == "policy" else None,
                                   **({"samples": samples} if samples > 1 else {}), "command": "brushbot paint"})
    p = result.painting
    folder.mkdir(parents=True, exist_ok=True)
    strokes_file.save(p, folder / "strokes.json")
    picture = render_painting(p, png_width)
    save_png(folder / "painting.png", picture)
    written = ["strokes.json", "painting.png"]
    if gif:
        write_gif(p, folder / "painting.gif")
        written.append("painting.gif")
    if svg:
        write_text(folder / "painting.svg", to_svg(p))
        written.append("painting.svg")
    mse = rendered_mse(p, result.target, picture)
    table = Table(title=f"brushbot paint → {folder}", show_header=False)
    table.add_row("planner", f"{plan.name}" + (f" ({reward_name})" if reward_name else "")
                  + (f", best of {samples} per bundle" if samples > 1 else ""))
    detail = f" ({opts.strokes} whole + {opts.tile_strokes} per tile)" if tiles > 1 else ""
    table.add_row("strokes", f"{len(p)}{detail}")
    table.add_row("colours", str(len(p.palette)) if p.palette else "continuous")
    table.add_row("canvas", f"{p.canvas.width_mm:.0f} × {p.canvas.height_mm:.0f} mm")
    table.add_row("seconds", f"{result.seconds:.2f}")
    table.add_row("MSE", f"{mse:.5f}")
    table.add_row("files", ", ".join(written))
    out.print(table)
    console.print(f"[green]wrote[/] {folder}")


def register(app: typer.Typer) -> None:
    app.command("paint")(paint)
