"""Training curves as a PNG (matplotlib, headless)."""

from __future__ import annotations

from pathlib import Path

from brushbot.core.atomic import atomic_path


def plot_curves(history: list[dict], path: str | Path, title: str = "training") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [h for h in history if "val_mse_200" in h]
    if not rows:
        return
    x = [r["seconds"] / 60 for r in rows]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.4), dpi=100)
    for n in (10, 30, 100, 200):
        key = f"val_mse_{n}"
        a1.plot(x, [r.get(key, float("nan")) for r in rows], label=f"{n} strokes")
    a1.set_xlabel("minutes")
    a1.set_ylabel("validation MSE (128²)")
    a1.set_yscale("log")
    a1.legend(fontsize=8)
    a2.plot(x, [r["reward"] for r in rows], color="tab:green")
    a2.set_xlabel("minutes")
    a2.set_ylabel("mean step reward")
    fig.suptitle(title)
    fig.tight_layout()
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp)
    plt.close(fig)


def plot_distill(history: list[dict], path: str | Path, title: str = "ranker") -> None:
    """A ``brushbot distill`` run's curves: per epoch (all rounds in a row) the training and
    held-out losses, and the fractions of the best refined gain the held-out first choice, first
    five and shortlist reach."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not history:
        return
    x = list(range(len(history)))  # every round's epochs in a row, each round from its start (epoch 0)
    trained = [(i, r["train_loss"]) for i, r in zip(x, history, strict=True) if r["train_loss"] is not None]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.4), dpi=100)
    a1.plot(*zip(*trained, strict=True), label="training")
    a1.plot(x, [r["val_loss"] for r in history], label="held-out paintings")
    a1.set_xlabel("epoch (0: the neutral start)")
    a1.set_ylabel("listwise cross-entropy")
    a1.legend(fontsize=8)
    a2.plot(x, [r["val_top1"] for r in history], label="first choice")
    a2.plot(x, [r["val_top5"] for r in history], label="first five (mean)")
    a2.plot(x, [r["val_listed"] for r in history], label="best of the shortlist")
    a2.set_xlabel("epoch (0: the neutral start)")
    a2.set_ylabel("fraction of the best refined gain")
    a2.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp)
    plt.close(fig)
