"""`brushbot train`: train a painting policy (model-based DDPG) with a live progress display."""

from __future__ import annotations

import signal
from pathlib import Path

import typer
from rich.live import Live
from rich.table import Table

from brushbot.cli.ui import console, progress_bar


def _stats_table(row: dict, minutes: float | None) -> Table:
    t = Table(show_header=False, box=None)
    t.add_row("updates", f"{row.get('updates', 0):,}", "env steps", f"{row.get('env_steps', 0):,}")
    t.add_row("minutes", f"{row.get('seconds', 0) / 60:.1f}" + (f" / {minutes:g}" if minutes else ""),
              "reward", f"{row.get('reward', float('nan')):.5f}")
    t.add_row("critic loss", f"{row.get('critic_loss', float('nan')):.4f}",
              "val MSE @200", f"{row.get('val_mse_200', float('nan')):.5f}")
    return t


def train(
    reward: str = typer.Option("cm-l1", "--reward", help="gan, l2, l1, cm-l2 or cm-l1."),
    data: Path = typer.Option(..., "--data", help="Folder of training images."),
    val: Path = typer.Option(..., "--val", help="Folder of validation images."),
    output: Path = typer.Option(Path("runs/train"), "-o", "--output", help="Run folder (checkpoints, log, policy)."),
    minutes: float = typer.Option(90.0, "--minutes", min=0.1, help="Wall-clock training budget."),
    updates: int = typer.Option(None, "--updates", min=1, help="Stop after this many updates instead."),
    resume: bool = typer.Option(False, "--resume", help="Continue the run in --output."),
    init: Path = typer.Option(None, "--init", help="Start from this policy or checkpoint (fine-tuning)."),
    seed: int = typer.Option(0, "--seed"),
    device: str = typer.Option("cpu", "--device", help="cpu or cuda."),
    limit: int = typer.Option(None, "--limit", min=1, help="Use only the first N training images."),
    envs: int = typer.Option(32, "--envs", min=1, help="Parallel paintings."),
    batch: int = typer.Option(32, "--batch", min=2, help="Minibatch size."),
    val_every: int = typer.Option(500, "--val-every", min=1, help="Updates between validations."),
    val_images: int = typer.Option(64, "--val-images", min=1, help="Validation images."),
    warmup: int = typer.Option(2000, "--warmup", min=1, help="Transitions collected before learning."),
    critic_warmup: int = typer.Option(2000, "--critic-warmup", min=0,
                                      help="Updates before the critic's gradient joins the actor's (fine-tunes: 300)."),
    lr_actor: float = typer.Option(2e-4, "--lr-actor", min=0.0,
                                   help="Actor learning rate (fine-tuning a converged policy: 5e-5)."),
    finish_sharpness: float = typer.Option(None, "--finish-sharpness", min=0.0,
                                           help="Cell-choice sharpness in the second half of each painting "
                                                "(default: the trained 2 throughout)."),
    placement: str = typer.Option("refined", "--placement",
                                  help="refined (closed-form proposals, refined by local rounds, that the head "
                                       "refines) or structure (error-drawn cells, strokes turned relative to the "
                                       "target's isophotes)."),
    canvas_size: int = typer.Option(64, "--canvas-size", min=32, max=256,
                                    help="Resolution the training paintings are painted at (128: as the policy paints "
                                         "at 128²; ~1.4× the time per update)."),
    explore: float = typer.Option(0.1, "--explore", min=0.0,
                                  help="Gumbel noise on a refined actor's choice while training (fraction of the "
                                       "map's best gain; 0 = the greedy choice it paints with)."),
    noise: float = typer.Option(0.03, "--noise", min=0.0, help="Std of the exploration noise on actions."),
    improve_samples: int = typer.Option(0, "--improve-samples", min=0, max=256,
                                        help="Also pull each actor stroke towards the best of this many exactly "
                                             "scored variations of it (local search; 0 = off)."),
) -> None:
    """Train a painting policy; Ctrl-C saves a checkpoint and the policy so far."""
    import torch

    from brushbot.core.errors import InputError
    from brushbot.learning.ddpg import TrainConfig
    from brushbot.learning.run import Run
    from brushbot.objectives.losses import ALL_LOSSES

    if reward not in ALL_LOSSES:
        raise InputError(f"unknown reward {reward!r}; choose from {', '.join(ALL_LOSSES)}")
    from brushbot.agent.placement import PLACEMENTS

    if placement not in PLACEMENTS:
        raise InputError(f"unknown --placement {placement!r}; choose from {', '.join(PLACEMENTS)}")
    if device.startswith("cuda") and not torch.cuda.is_available():
        raise InputError("--device cuda: no CUDA device is available here")
    cfg = TrainConfig(reward=reward, seed=seed, device=device, envs=envs, batch=batch, val_every=val_every,
                      val_images=val_images, warmup=warmup, checkpoint_every=max(val_every, 200),
                      critic_warmup=critic_warmup, improve_samples=improve_samples, lr_actor=lr_actor,
                      finish_sharpness=finish_sharpness, placement=placement, canvas_size=canvas_size,
                      explore=explore, noise=noise)
    with progress_bar("preparing") as update:
        def status(what: str, i: int, n: int) -> None:
            update(i, n, description=what)

        run = Run(cfg, data, val, output, resume=resume, init_from=init, limit=limit, status=status)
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
                  f"resume with: brushbot train --resume -o {output} --data {data} --val {val}")


def register(app: typer.Typer) -> None:
    app.command("train")(train)
