"""`brushbot train`: train a painting policy (model-based DDPG) with a live progress display."""

from __future__ import annotations

import signal

import typer
from rich.live import Live
from rich.table import Table

from brushbot.cli.config_options import options_from, split_options
from brushbot.cli.ui import console, progress_bar
from brushbot.learning.config import RunConfig, TrainConfig


def _stats_table(row: dict, minutes: float | None) -> Table:
    t = Table(show_header=False, box=None)
    t.add_row("updates", f"{row.get('updates', 0):,}", "env steps", f"{row.get('env_steps', 0):,}")
    t.add_row("minutes", f"{row.get('seconds', 0) / 60:.1f}" + (f" / {minutes:g}" if minutes else ""),
              "reward", f"{row.get('reward', float('nan')):.5f}")
    t.add_row("critic loss", f"{row.get('critic_loss', float('nan')):.4f}",
              "val MSE @200", f"{row.get('val_mse_200', float('nan')):.5f}")
    return t


@options_from(RunConfig, TrainConfig)
def train(**options) -> None:
    """Train a painting policy; Ctrl-C saves a checkpoint and the policy so far. Every option is a
    field of learning/config.py's RunConfig or TrainConfig, with its default there."""
    import torch

    from brushbot.core.errors import InputError
    from brushbot.learning.run import Run

    rc, cfg = split_options(options, RunConfig, TrainConfig)
    if cfg.device.startswith("cuda") and not torch.cuda.is_available():
        raise InputError(f"--device {cfg.device}: no CUDA device is available here")
    if cfg.device.startswith("cuda:") and int(cfg.device[5:]) >= torch.cuda.device_count():
        raise InputError(f"--device {cfg.device}: this machine has {torch.cuda.device_count()} CUDA device(s)")
    minutes, updates, output = rc.minutes, rc.updates, rc.output
    with progress_bar("preparing") as update:
        def status(what: str, i: int, n: int) -> None:
            update(i, n, description=what)

        run = Run(cfg, rc.data, rc.val, output, resume=rc.resume, init_from=rc.init, limit=rc.limit, status=status)
    stop = {"now": False}

    def on_sigint(*_):
        stop["now"] = True
        console.print("[yellow]stopping: saving a checkpoint…[/]")

    old = signal.signal(signal.SIGINT, on_sigint)
    last: dict = {}
    try:
        with Live(_stats_table({}, minutes), console=console, refresh_per_second=2) as live:
            def on_log(row: dict) -> None:
                last.update(row)
                live.update(_stats_table(last, None if updates else minutes))

            run.train(None if updates else minutes, max_updates=updates, on_log=on_log, stop=lambda: stop["now"])
    finally:
        signal.signal(signal.SIGINT, old)
    console.print(f"[green]saved[/] {output / 'policy.pt'} ({run.trainer.updates:,} updates); "
                  f"resume with: brushbot train --resume -o {output} --data {rc.data} --val {rc.val}")


def register(app: typer.Typer) -> None:
    app.command("train")(train)
