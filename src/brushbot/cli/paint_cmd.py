"""`brushbot paint`: photo → strokes.json + painting.png (+ GIF, SVG)."""

from __future__ import annotations

import json
from enum import Enum
from pathlib import Path

import typer
from rich.table import Table

from brushbot.cli.ui import console, out, progress_bar

#: Rich help panels: what everyone uses, then sizes, then the bundle painters' expert knobs.
SIZES = "Sizes and tiles"
EXPERT = "Expert: greedy and policy planners"


class PlannerName(str, Enum):
    greedy = "greedy"
    policy = "policy"
    search = "search"


class Reward(str, Enum):
    l2 = "l2"
    l1 = "l1"
    cm_l2 = "cm-l2"
    cm_l1 = "cm-l1"


def paint(
    photo: Path = typer.Argument(..., metavar="PHOTO", help="The photo to paint (PNG, JPEG, ...)."),
    output: Path = typer.Option(None, "-o", "--output", metavar="FOLDER", show_default="./<photo name>/",
                                help="Output folder (created; an existing file there is an error)."),
    strokes: int = typer.Option(None, "--strokes", "-n", min=0, metavar="N", show_default="200",
                                help="Strokes on the whole canvas."),
    arm: bool = typer.Option(False, "--arm", metavar="",
                             help="Plan for the robot arm: its sheet (the saved calibration, else the built-in "
                                  "arm), its brushes coarse to fine, within --minutes; robot run paints it as is."),
    minutes: float = typer.Option(None, "--minutes", min=1.0, metavar="MIN", show_default="60",
                                  help="With --arm: the job's time budget, mixing and brush changes included."),
    colors: int = typer.Option(None, "--colors", "-k", min=0, max=64, metavar="K", show_default="10",
                               help="Paints, chosen from the photo before planning; every stroke is planned "
                                    "in one of them (0 = continuous colour)."),
    planner: PlannerName = typer.Option(None, "--planner", show_default="policy when --policy is given, else greedy",
                                        help="greedy: closed-form strokes refined by exact scores, no training; "
                                             "policy: a trained network; search: many random candidates per "
                                             "stroke (slow)."),
    policy: str = typer.Option(None, "--policy", metavar="NAME|FILE.pt", show_default="cm-l1",
                               help="Policy planner: a bundled policy (cm-l1, l1, l2, cm-l2, gan) or a .pt file."),
    reward: Reward = typer.Option(None, "--reward", show_default="cm-l1 for greedy, l2 for search",
                                  help="Greedy and search planners: the loss each stroke lowers most (cm-: "
                                       "weighted by the content mask)."),
    mask: Path = typer.Option(None, "--mask", metavar="IMAGE",
                              help="Your own content mask (white = important): more effort there, the rest "
                                   "painted coarsely (the greedy and search planners then use the cm- form of "
                                   "--reward)."),
    gif: bool = typer.Option(False, "--gif", metavar="", help="Also write painting.gif (the stroke sequence)."),
    svg: bool = typer.Option(False, "--svg", metavar="", help="Also write painting.svg (layers in paint order)."),
    seed: int = typer.Option(0, "--seed", metavar="N", help="Random seed (planner choices, palette)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", metavar="", help="No progress bar and no summary."),
    as_json: bool = typer.Option(False, "--json", metavar="",
                                 help="Print the summary as one JSON object on stdout (instead of the table)."),
    tiles: int = typer.Option(None, "--tiles", "-t", min=1, metavar="N", rich_help_panel=SIZES,
                              show_default="5 for greedy and policy (the paper's 125 + 25 x 125), 1 for search",
                              help="Tiles across the width for a finer second pass (1 = none)."),
    tile_strokes: int = typer.Option(None, "--tile-strokes", min=0, metavar="N", rich_help_panel=SIZES,
                                     show_default="125",
                                     help="Strokes per tile."),
    size: int = typer.Option(None, "--size", min=32, max=4096, metavar="PX", rich_help_panel=SIZES,
                             show_default="512",
                             help="Working width of the photo in pixels."),
    width_mm: float = typer.Option(None, "--width-mm", min=1.0, metavar="MM", rich_help_panel=SIZES,
                                   show_default="200; with --arm the arm's sheet", help="Physical canvas width."),
    png_width: int = typer.Option(1024, "--png-width", min=16, max=8192, metavar="PX", rich_help_panel=SIZES,
                                  help="Width of painting.png."),
    samples: int = typer.Option(1, "--samples", min=1, max=64, metavar="N", rich_help_panel=EXPERT,
                                help="Paint each bundle of strokes N ways and keep the one closest to the photo: "
                                     "N times the work, usually a little closer (4: 5 of 6 test photos, by "
                                     "0.5-6 %)."),
    late_bundle: int = typer.Option(None, "--late-bundle", min=1, max=40, metavar="N", rich_help_panel=EXPERT,
                                    show_default="greedy and l2 policy 10, other policies 20; 20 on tiles; "
                                                 "trained with 5",
                                    help="Strokes placed together per step from stroke 80 of its 200 on."),
    middle_bundle: int = typer.Option(None, "--middle-bundle", min=1, max=40, metavar="N", rich_help_panel=EXPERT,
                                      show_default="greedy 2 while blocking in, then 5; l2 policy 5, other "
                                                   "policies 10; 10 on tiles",
                                      help="Strokes placed together per step from stroke 30 until the late bundles."),
) -> None:
    """Paint PHOTO: plan brush strokes and write strokes.json and painting.png into ./<photo name>/."""
    from brushbot.cli.outputs import output_folder
    from brushbot.core.errors import InputError
    from brushbot.core.image_io import read_photo

    name = planner.value if planner is not None else ("policy" if policy is not None else "greedy")
    reward_name = reward.value if reward is not None else None
    if policy is not None and name != "policy":
        raise InputError(f"--policy applies to the policy planner, not --planner {name}")
    if samples > 1 and name == "search":
        raise InputError("--samples applies to the greedy and policy planners (the search planner already picks the "
                         "best of many candidates per stroke)")
    if (late_bundle is not None or middle_bundle is not None) and name == "search":
        raise InputError("--late-bundle and --middle-bundle apply to the greedy and policy planners")
    if minutes is not None and not arm:
        raise InputError("--minutes is the time budget of an --arm plan")
    if arm:
        given = [f for f, v in (("--strokes", strokes), ("--tiles", tiles), ("--tile-strokes", tile_strokes),
                                ("--width-mm", width_mm), ("--mask", mask)) if v is not None]
        if given:
            raise InputError("--arm plans its strokes, brushes and sheet from the time budget; drop "
                             + ", ".join(given))
    folder = output_folder(output, photo.stem)  # checked before any work
    source = read_photo(photo)  # read and decoded once, hashed from the same bytes

    from brushbot.core import strokes_file
    from brushbot.core.atomic import write_text
    from brushbot.core.image_io import save_png
    from brushbot.painter import PaintOptions, paint_image, rendered_mse, source_meta
    from brushbot.planners.bundles import BundleSettings
    from brushbot.planners.masking import user_mask
    from brushbot.planners.registry import make_planner, masked_reward
    from brushbot.render.export import render_painting
    from brushbot.render.gif import write_gif
    from brushbot.render.svg import to_svg

    image = source.image
    h0, w0 = image.shape[:2]
    given = {"strokes": strokes, "tiles": tiles, "tile_strokes": tile_strokes, "colors": colors, "size": size,
             "width_mm": width_mm, "seed": seed}
    opts = PaintOptions(**{k: v for k, v in given.items() if v is not None})  # the rest: the library's defaults
    own_mask = user_mask(mask, (max(1, round(opts.size * h0 / w0)), opts.size)) if mask is not None else None
    if own_mask is not None:
        reward_name = masked_reward(name, reward_name)  # a mask weights the same loss
    given = {"late_bundle": late_bundle, "middle_bundle": middle_bundle}
    bundles = BundleSettings(samples=samples, **{k: v for k, v in given.items() if v is not None})
    plan = make_planner(name, reward=reward_name, policy=policy, seed=seed, bundles=bundles)
    if own_mask is not None and not plan.uses_mask:
        raise InputError(f"--mask needs a policy that reads a content mask (cm-l1, cm-l2); {plan.policy_name} "
                         "does not")
    meta = {**source_meta(source), "source_path": str(photo), "reward": plan.reward,
            "policy": plan.policy_name if name == "policy" else None,
            **({"samples": samples} if samples > 1 else {}), "command": "brushbot paint" + (" --arm" if arm else "")}
    job = None
    with progress_bar(f"painting {photo.name}" + (" for the arm" if arm else ""), disable=quiet) as update:
        if arm:
            from brushbot.arm_plan import ArmBudget, plan_for_arm

            job = plan_for_arm(image, plan, opts, ArmBudget(**({} if minutes is None else {"minutes": minutes})),
                               progress=update, meta=meta)
            result = job.result
        else:
            result = paint_image(image, plan, opts, mask=own_mask, progress=update, meta=meta)
        update(len(result.painting), len(result.painting))  # the bar ends at the strokes written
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
    summary = _summary(p, result, plan.name, plan.reward, samples, rendered_mse(p, result.target, picture), folder,
                       written)
    if job is not None:
        e = job.estimate
        summary["arm"] = {"minutes": job.budget.minutes, "job_s": round(e.job_s), "arm_s": round(e.total_s),
                          "strokes_per_brush": {f"{w:g}": n for w, n in sorted(e.strokes_per_brush.items(),
                                                                               reverse=True)},
                          "cleans_per_stroke": round(sum(e.cleans.values()) / max(e.strokes, 1), 3),
                          "prompts": e.prompts + e.brush_changes}
    if as_json:
        typer.echo(json.dumps(summary))
    elif not quiet:
        _print_table(summary)
        console.print(f"[green]wrote[/] {folder}")


def _summary(p, result, planner: str, reward: str | None, samples: int, mse: float, folder: Path,
             written: list[str]) -> dict:
    """What was painted, from the painting itself: its stroke counts are those in strokes.json."""
    meta = p.meta
    return {
        "folder": str(folder), "files": written, "planner": planner, "reward": reward, "samples": samples,
        "strokes": len(p), "strokes_whole": int(meta.get("strokes_whole", len(p))),
        "tiles": int(meta.get("tiles", 0)), "strokes_per_tile": int(meta.get("strokes_per_tile", 0)),
        "paints": len(p.palette), "canvas_mm": [round(p.canvas.width_mm, 3), round(p.canvas.height_mm, 3)],
        "seconds": round(result.seconds, 3), "mse": round(mse, 6),
    }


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
    app.command("paint")(paint)
