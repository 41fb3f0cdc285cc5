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
