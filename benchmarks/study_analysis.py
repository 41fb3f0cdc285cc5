"""The content-mask study's pre-registered analysis (docs/RESULTS.md, "Content-mask study").

Primary: strokes to the first MTCNN detection (p > 0.5, checked every 5 strokes; none within 200
counts as 205), each map against ``l2`` (and ``none``) by a paired two-sided Wilcoxon signed-rank
test, medians with bootstrap 95 % intervals; detection by 20 / 30 / 50 strokes against ``l2`` by an
exact McNemar test. Secondary: MSE at 200 strokes, MSE inside the target's face box at 30 and 200, Haar.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy import stats

THRESHOLD = 0.5
NEVER = 205
AT = (20, 30, 50)


def first_detection(found: np.ndarray, steps: np.ndarray) -> np.ndarray:
    return np.where(found.any(1), steps[found.argmax(1)], NEVER)


def boot_ci(x: np.ndarray, fn=np.median, reps: int = 2000, seed: int = 0) -> tuple[float, float]:
    rng = np.random.default_rng(seed)
    vals = [fn(x[rng.integers(0, len(x), len(x))]) for _ in range(reps)]
    return float(np.percentile(vals, 2.5)), float(np.percentile(vals, 97.5))


def mcnemar(a: np.ndarray, b: np.ndarray) -> float:
    """Exact two-sided McNemar p for paired booleans."""
    n01, n10 = int((~a & b).sum()), int((a & ~b).sum())
    return 1.0 if n01 + n10 == 0 else float(stats.binomtest(n01, n01 + n10, 0.5).pvalue)


def load_parts(paths: list[Path]) -> dict[str, np.ndarray]:
    """The results of one set painted in parts (``--start``), joined along the image axis; the
    maps are those every part has."""
    parts = [dict(np.load(p)) for p in paths]
    keys = [k for k in parts[0] if all(k in q for q in parts)]
    same = [k for k in keys if k.endswith(".steps") or parts[0][k].ndim == 0]  # one value for the whole set
    return {k: parts[0][k] if k in same else np.concatenate([q[k] for q in parts]) for k in keys}


def analyse(paths: list[Path], plot: Path | None = None) -> str:
    r = load_parts(paths)
    maps = [k.removesuffix(".found") for k in r if k.endswith(".found")]
    steps = r[f"{maps[0]}.steps"]
    first = {m: first_detection(r[f"{m}.found"], steps) for m in maps}
    n = len(first[maps[0]])
    lines = [f"n = {n} paintings ({int(r['target_face'].sum())} targets with an MTCNN face)", "",
             "| map | median strokes to 1st detection [95 % CI] | vs l2 (Wilcoxon p) | vs none (Wilcoxon p) | "
             + " | ".join(f"detected by {k} (McNemar p vs l2)" for k in AT) + " |",
             "|---|---|---|---|" + "---|" * len(AT)]

    def versus(f: np.ndarray, ref: str, m: str) -> str:
        if ref not in first or m == ref:
            return "—"
        base = first[ref]
        change = (np.median(f) - np.median(base)) / np.median(base)
        p = stats.wilcoxon(f, base).pvalue if np.any(f != base) else 1.0
        return f"{change:+.0%} ({p:.2g})"

    ref = first.get("l2", first.get("none"))
    for m in maps:
        f = first[m]
        lo, hi = boot_ci(f)
        cells = []
        for k in AT:
            d = f <= k
            q = f" ({mcnemar(ref <= k, d):.2g})" if m != "l2" and "l2" in first else ""
            cells.append(f"{d.mean():.1%}{q}")
        lines.append(f"| {m} | {np.median(f):.0f} [{lo:.0f}, {hi:.0f}] | {versus(f, 'l2', m)} | "
                     f"{versus(f, 'none', m)} | " + " | ".join(cells) + " |")
    lines += ["", "| map | MSE@200 [95 % CI] | face-box MSE@30 | face-box MSE@200 | Haar at 30 / 50 / 200 |",
              "|---|---|---|---|---|"]
    i30, i200 = list(steps).index(30), list(steps).index(200)
    for m in maps:
        mse, box = r[f"{m}.mse"], r[f"{m}.box_mse"]
        lo, hi = boot_ci(mse[:, i200], np.mean)
        haar = " / ".join(f"{v:.1%}" for v in (r[f"{m}.haar"] > THRESHOLD).mean(0))
        lines.append(f"| {m} | {mse[:, i200].mean():.5f} [{lo:.5f}, {hi:.5f}] | {box[:, i30].mean():.4f} | "
                     f"{box[:, i200].mean():.5f} | {haar} |")
    text = "\n".join(lines)
    print(text)
    if plot is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 3.6), dpi=120)
        for m in maps:
            ax.plot(steps, r[f"{m}.found"].mean(0), label=m)
        ax.set_xlabel("strokes")
        ax.set_ylabel("face found within N strokes")
        ax.set_title(f"{paths[0].stem.split('-')[0]}: n = {n}")
        ax.grid(alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(plot)
    return text


def compare(default: list[Path], search: list[Path], name: str = "l2", at: tuple[int, ...] = (10, 30, 50, 100, 200),
            labels: tuple[str, str] = ("default", "search"), other: str | None = None) -> str:
    """Two planners on the images both painted (the second's are the first of the first's; by
    default the default planner against the search planner), with the weight map ``name`` (the
    second with ``other``, if given): MSE after ``at`` strokes, the paired ratio first / second
    (mean over images, bootstrap 95 % interval), the strokes to the first MTCNN detection and the
    share detected by 20 / 30 / 50."""
    d, s = load_parts(default), load_parts(search)
    if other is not None:
        s = {k.replace(f"{other}.", f"{name}.", 1): v for k, v in s.items() if k.startswith(f"{other}.")}
    n = len(s[f"{name}.mse"])
    steps = list(d[f"{name}.steps"])
    one, two = labels
    lines = [f"n = {n} paintings, map {name}" + (f" (the second: {other})" if other else ""), "",
             f"| strokes | {one} MSE | {two} MSE | {one} / {two} [95 % CI] |", "|---|---|---|---|"]
    for k in at:
        i = steps.index(k)
        a, b = d[f"{name}.mse"][:n, i], s[f"{name}.mse"][:, i]
        ratio = a / b
        lo, hi = boot_ci(ratio, np.mean)
        lines.append(f"| {k} | {a.mean():.5f} | {b.mean():.5f} | {ratio.mean():.3f} [{lo:.3f}, {hi:.3f}] |")
    fd = first_detection(d[f"{name}.found"][:n], d[f"{name}.steps"])
    fs = first_detection(s[f"{name}.found"], s[f"{name}.steps"])
    p = stats.wilcoxon(fd, fs).pvalue if np.any(fd != fs) else 1.0
    lines += ["", f"median strokes to the first detection: {one} {np.median(fd):.0f} [{boot_ci(fd)[0]:.0f}, "
              f"{boot_ci(fd)[1]:.0f}], {two} {np.median(fs):.0f} [{boot_ci(fs)[0]:.0f}, {boot_ci(fs)[1]:.0f}] "
              f"(Wilcoxon p = {p:.2g})"]
    for k in (20, 30, 50):
        i = steps.index(k)
        a, b = d[f"{name}.found"][:n, i], s[f"{name}.found"][:, i]
        lines.append(f"detected by {k}: {one} {a.mean():.1%}, {two} {b.mean():.1%} (McNemar p = {mcnemar(a, b):.2g})")
    text = "\n".join(lines)
    print(text)
    return text
