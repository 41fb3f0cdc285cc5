"""`brushbot distill`: train a shortlist policy's ranker on the search's exact gains."""

from __future__ import annotations

import typer

from brushbot.cli.config_options import options_from, split_options
from brushbot.cli.ui import console, progress_bar
from brushbot.cluster.config import ClusterConfig
from brushbot.learning.config import DistillConfig, DistillRunConfig


@options_from(DistillRunConfig, DistillConfig, ClusterConfig)
def distill(**options) -> None:
    """Train the ranker of a shortlist policy: paint training images, label every state's proposals
    with the exact gain each would have once refined, and learn that ranking. Every option is a
    field of learning/config.py's DistillRunConfig or DistillConfig, or of cluster/config.py's
    ClusterConfig, with its default there. Each batch of 8 paintings is painted and labelled as a
    shard, on all cores (with the cluster extra), --workers N processes or a Dask cluster
    (--cluster), and kept in OUTPUT/shards/ as it completes: the same command again goes on."""
    from brushbot.cluster.engine import engine_for
    from brushbot.learning.distill_run import run_distill

    rc, cfg, cc = split_options(options, DistillRunConfig, DistillConfig, ClusterConfig)
    with progress_bar("preparing") as update:
        def status(what: str, i: int, n: int) -> None:
            update(i, n, description=what)

        def on_epoch(row: dict) -> None:
            trained = "start" if row["train_loss"] is None else f"training loss {row['train_loss']:.3f}"
            console.print(f"epoch {row['epoch']:>3} ({trained}): held-out loss {row['val_loss']:.3f}; of the best "
                          f"refined gain, the first choice reaches {row['val_top1']:.3f}, the shortlist "
                          f"{row['val_listed']:.3f}")

        policy = run_distill(cfg, rc.data, rc.output, status=status, on_epoch=on_epoch, engine=engine_for(cc))
    console.print(f"[green]saved[/] {policy}; paint with: brushbot paint PHOTO --planner policy --policy {policy}")


def register(app: typer.Typer) -> None:
    app.command("distill")(distill)
