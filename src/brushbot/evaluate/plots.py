"""Plots of an evaluation (matplotlib, headless): the paper's Fig. 11 and error-vs-strokes curves."""

from __future__ import annotations

from pathlib import Path

from brushbot.core.atomic import atomic_path
from brushbot.evaluate.result import EvalResult
from brushbot.evaluate.summary import face_within, mean_curve


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> None:
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp)


def plot_face_detection(result: EvalResult, path: Path) -> None:
    """Proportion of paintings with a face detected within N strokes, per planner."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 4), dpi=110)
    for p in result.curves:
        label = f"{p} (MTCNN)" if result.config.haar else p
        (line,) = ax.plot(result.steps, face_within(result, p), label=label)
        if result.config.haar:
            ax.plot(result.steps, face_within(result, p, "haar_face"), ls="--", color=line.get_color(),
                    label=f"{p} (Haar)")
    ax.set_xlabel("strokes")
    ax.set_ylabel(f"paintings with a face (MTCNN p > {result.config.threshold:g})")
    ax.set_ylim(0, 1.02)
    ax.set_title(f"face detected within N strokes ({len(result.names)} images)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def plot_errors(result: EvalResult, path: Path) -> None:
    """Mean MSE, content-weighted MSE, SSIM and face probability against strokes."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(9, 6.5), dpi=110)
    panels = [("mse", "MSE", True), ("cm_mse", "content-weighted MSE", True), ("ssim", "SSIM", False),
              ("face_prob", "mean MTCNN face probability", False)]
    for ax, (m, label, log) in zip(axes.ravel(), panels, strict=True):
        for p in result.curves:
            ax.plot(result.steps, mean_curve(result, p, m), label=p)
        ax.set_xlabel("strokes")
        ax.set_ylabel(label)
        if log:
            ax.set_yscale("log")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"quality vs strokes ({len(result.names)} images, 128²)")
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)
