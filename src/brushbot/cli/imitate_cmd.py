"""`brushbot imitate`: train the learned placement's ranker to paint where the search planner paints."""

from __future__ import annotations

import typer

from brushbot.cli.config_options import options_from, split_options
from brushbot.cli.ui import console, progress_bar
from brushbot.learning.config import ImitationConfig


@options_from(ImitationConfig)
def imitate(**options) -> None:
    """Train a learned-placement policy by imitating the search planner (DAgger rounds: paint,
    label each bundle's state with the search's next strokes, train the ranker). Every option is a
    field of learning/config.py's ImitationConfig, with its default there; a run started again
    over the same --output reuses the rounds it has labelled."""
    from brushbot.learning.imitation_run import ImitationRun

    (cfg,) = split_options(options, ImitationConfig)
    with progress_bar("preparing") as update:
        def status(what: str, i: int, n: int) -> None:
            update(i, n, description=what)

        run = ImitationRun(cfg, status=status)
        run.run()
    for row in run.history:
        console.print(f"round {row['round']}: {row['states']:,} states, validation MSE@30 "
                      f"{row['val_mse_30']:.5f}, @200 {row['val_mse_200']:.5f}")
    console.print(f"[green]saved[/] {cfg.output / 'best-policy.pt'}; paint with: "
                  f"brushbot paint PHOTO --planner policy --policy {cfg.output / 'best-policy.pt'}")


def register(app: typer.Typer) -> None:
    app.command("imitate")(imitate)
