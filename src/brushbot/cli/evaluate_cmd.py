"""`brushbot evaluate`: the paper's AI study — face detection and quality against strokes."""

from __future__ import annotations

import shlex
import sys
from pathlib import Path

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.table import Table

from brushbot.cli.config_options import field_option
from brushbot.cluster.config import ClusterConfig

#: Piped output gets a wide table rather than rich's 80-column default (which truncates it).
console = Console(highlight=False, width=None if sys.stdout.isatty() else 150)
DEFAULT_POLICIES = "cm-l1,l1,l2,cm-l2,gan"


def evaluate_command(
    images: Path = typer.Option(..., "--images", help="Folder of target photos (centre-cropped to squares)."),
    output: Path = typer.Option(..., "-o", "--output", help="Folder for the CSV, plots, grids and summary."),
    policies: str = typer.Option(DEFAULT_POLICIES, "--policies",
                                 help="Comma-separated planners: greedy[:<loss>], search[:<loss>], policy names."),
    limit: int | None = typer.Option(None, "--limit", min=1, help="Only the first N images (name order)."),
    strokes: int = typer.Option(750, "--strokes", min=1, help="Strokes per painting."),
    every: int | None = typer.Option(
        None, "--every", min=1, help="Score every N strokes (1 = each stroke); default: a dense schedule."),
    threshold: float = typer.Option(0.5, "--threshold", min=0.0, max=1.0,
                                    help="MTCNN probability above which a face counts."),
    size: int = typer.Option(128, "--size", min=16, max=1024, help="Target canvas size in pixels."),
    batch: int = typer.Option(50, "--batch", min=1, help="Targets painted together."),
    grid_samples: int = typer.Option(8, "--grid-samples", min=0, help="Images that get a stroke grid."),
    seed: int = typer.Option(0, "--seed", help="Seed for planners that draw random numbers."),
    haar: bool = typer.Option(False, "--haar", help="Also record OpenCV's Haar cascade (a second opinion; "
                              "slower: ~30 ms per canvas)."),
    search_candidates: int | None = typer.Option(
        None, "--search-candidates", min=1,
        help="Random candidates per stroke of the search planners (fewer: faster, rougher; "
             "default: the planner's own)."),
    search_rounds: int | None = typer.Option(
        None, "--search-rounds", min=0,
        help="Refinement rounds per stroke of the search planners (default: the planner's own)."),
    workers: int | None = field_option(ClusterConfig, "workers"),
    cluster: str | None = field_option(ClusterConfig, "cluster"),
) -> None:
    """Paint every image with every planner and record MSE, PSNR, SSIM, content-weighted MSE and the
    MTCNN face probability along the stroke sequence; write evaluation.csv, summary.json,
    face_detection.png (the paper's Fig. 11), errors.png and grids/ (strokes × planners).

    Each planner × batch of --batch images is a shard, kept in OUTPUT/shards/ as it completes: the
    same command again goes on where it stopped. Shards run on all cores (with the cluster
    extra), on --workers N processes, or on a Dask cluster (--cluster)."""
    from brushbot.cluster.engine import engine_for
    from brushbot.cluster.store import ShardStore
    from brushbot.core.image_folder import list_images
    from brushbot.evaluate.feature_distance import LABEL
    from brushbot.evaluate.images import load_targets
    from brushbot.evaluate.outputs import write_csv, write_grids, write_summary
    from brushbot.evaluate.plots import plot_errors, plot_face_detection
    from brushbot.evaluate.runner import EvalConfig, evaluate
    from brushbot.evaluate.summary import summarise
    from brushbot.planners.registry import planner_from_name

    engine = engine_for(ClusterConfig(workers=workers, cluster=cluster))
    names = [n.strip() for n in policies.split(",") if n.strip()]
    if not names:
        raise typer.BadParameter("--policies needs at least one name")
    search = {k: v for k, v in (("candidates", search_candidates), ("rounds", search_rounds)) if v is not None}
    planners = {n: planner_from_name(n, seed=seed, **search) for n in names}
    paths = list_images(images, limit)
    targets = load_targets(paths, size)
    cfg = EvalConfig(strokes=strokes, every=every, threshold=threshold, batch=batch,
                     grid_samples=grid_samples, haar=haar)
    console.print(f"evaluating {len(names)} planner(s) on {len(paths)} images from {images}, "
                  f"{strokes} strokes")
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), TimeRemainingColumn(), console=console) as bar:
        task = bar.add_task("paintings (planner × image)", total=len(paths) * len(names))
        result = evaluate(planners, targets, [p.name for p in paths], cfg,
                          progress=lambda done, total: bar.update(task, completed=done, total=total),
                          engine=engine, store=ShardStore(output / "shards"))
    if result.reused_shards:
        console.print(f"reused {result.reused_shards} finished shard(s) from {output}/shards")
    write_csv(result, output / "evaluation.csv")
    write_summary(result, output / "summary.json", "brushbot " + shlex.join(sys.argv[1:]))
    plot_face_detection(result, output / "face_detection.png")
    plot_errors(result, output / "errors.png")
    grids = write_grids(result, output / "grids")
    rows = summarise(result)
    budgets = list(rows[0].face_within) if rows else []
    t = Table("planner", *[f"face≤{b}" for b in budgets], "MSE", "PSNR", "SSIM", "CM-MSE", "feat.dist",
              "paint s", title=f"{len(paths)} images, {strokes} strokes (final values)")
    for r in rows:
        t.add_row(r.planner, *[f"{r.face_within[b]:.0%}" for b in budgets], f"{r.final['mse']:.4f}",
                  f"{r.final['psnr']:.2f}", f"{r.final['ssim']:.3f}", f"{r.final['cm_mse']:.4f}",
                  f"{r.feature_distance:.1f}", f"{r.paint_seconds:.1f}")
    console.print(t)
    console.print(f"feat. dist. = {LABEL}")
    console.print(f"wrote {output}/evaluation.csv, summary.json, face_detection.png, errors.png, "
                  f"{len(grids)} grid(s) in {output}/grids")


def register(app: typer.Typer) -> None:
    app.command("evaluate")(evaluate_command)
