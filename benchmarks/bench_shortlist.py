"""A shortlist policy against its neutral ranker, the greedy planner and the search planner.

    python benchmarks/bench_shortlist.py paint --policy weights/policies/cm-l1.pt \
        --faces ../shared/data/faces/val --start 0 --images 100 -o shortlist/cm-l1-0.npz
    python benchmarks/bench_shortlist.py analyse shortlist/cm-l1-*.npz --map imagenet \
        --greedy study/default-*.npz --search study/search-*.npz

``paint`` paints each face (128², one pass, 200 strokes, as ``brushbot evaluate`` and the study
paint) with the policy and with the same policy's ranker made neutral (the ablation: it then
shortlists the map's own best) and with the greedy planner (its 32² map) under the policy's reward, replaying
each painting every 5 strokes: MTCNN's first detection,
MSE, MSE in the face box (``study_content_mask.score``), and the seconds a painting. ``analyse``
pairs them by image with the content-mask study's files of the search planner (and of the
greedy, ``default``, if it was not painted here), under the policy's weight map (``imagenet``
for cm rewards, ``l2`` for l2): MSE ratios after 30 / 50 / 100 / 200 strokes (mean over
images, bootstrap 95 % intervals of the ratio of means) and strokes to the first detection
(medians, bootstrap intervals, Wilcoxon).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path[:0] = [str(Path(__file__).parent), str(Path(__file__).resolve().parents[1] / "tools")]
from study_analysis import boot_ci, first_detection, load_parts  # noqa: E402
from study_content_mask import face_boxes, score, weight_maps  # noqa: E402

from brushbot.agent.actor import neutral_actor  # noqa: E402
from brushbot.agent.policy_file import LoadedPolicy, load_policy  # noqa: E402
from brushbot.core.image_folder import list_images  # noqa: E402
from brushbot.evaluate.images import load_targets  # noqa: E402
from brushbot.planners.policy import PolicyPlanner  # noqa: E402
from brushbot.planners.registry import make_planner  # noqa: E402

AT = (30, 50, 100, 200)


def paint(args: argparse.Namespace) -> None:
    torch.set_num_threads(args.threads)
    pol = load_policy(args.policy)
    paths = list_images(args.faces, args.start + args.images)[args.start:]
    targets = load_targets(paths, 128)
    faces, boxes = face_boxes(targets)
    masks = weight_maps("imagenet" if pol.spec.use_mask else "l2", targets, faces, None)
    out: dict[str, np.ndarray] = {"names": np.array([p.name for p in paths])}
    for name in args.ways.split(","):
        if name == "greedy":
            planner = make_planner("greedy", reward=pol.reward)
        else:
            actor = neutral_actor(pol.actor) if name == "neutral" else pol.actor
            planner = PolicyPlanner(LoadedPolicy(actor, pol.spec, pol.reward, pol.meta), str(args.policy), name=name)
        start = time.perf_counter()
        for key, value in score(planner, targets, masks, boxes, args.batch).items():
            out[f"{name}.{key}"] = value
        out[f"{name}.seconds"] = np.array([(time.perf_counter() - start) / len(targets)])
        print(f"{name}: {out[f'{name}.seconds'][0]:.2f} s a painting (with replays)", flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    np.savez(args.out.with_suffix(".tmp.npz"), **out)
    args.out.with_suffix(".tmp.npz").replace(args.out)


def ratio_ci(a: np.ndarray, b: np.ndarray, reps: int = 2000) -> tuple[float, float, float]:
    """Ratio of means a / b with a paired bootstrap 95 % interval."""
    rng = np.random.default_rng(0)
    idx = rng.integers(0, len(a), (reps, len(a)))
    boot = a[idx].mean(1) / b[idx].mean(1)
    return float(a.mean() / b.mean()), float(np.percentile(boot, 2.5)), float(np.percentile(boot, 97.5))


def analyse(args: argparse.Namespace) -> list[str]:
    """The tables, as markdown lines (also printed)."""
    from scipy import stats

    lines: list[str] = []
    say = lines.append

    mine = load_parts(args.results)
    names = list(mine["names"])
    rows: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for way in ("policy", "neutral", "greedy"):
        if f"{way}.mse" in mine:
            rows[way] = mine[f"{way}.mse"], first_detection(mine[f"{way}.found"], mine[f"{way}.steps"])
    for label, files in (("greedy", args.greedy), ("search", args.search)):
        if not files or label in rows:  # a greedy painted beside the policy is the one compared
            continue
        theirs = load_parts(files)
        index = {n: i for i, n in enumerate(theirs["names"])}
        if not all(n in index for n in names):
            keep = [i for i, n in enumerate(names) if n in index]
            say(f"({label}: {len(keep)} of the {len(names)} images painted; comparing on those)")
        take = np.array([index.get(n, -1) for n in names])
        ok = take >= 0
        like = next(k.removesuffix(".mse") for k in mine if k.endswith(".mse"))
        mse = np.full_like(mine[f"{like}.mse"], np.nan)
        mse[ok] = theirs[f"{args.map}.mse"][take[ok]]
        found = np.zeros_like(mine[f"{like}.found"])
        found[ok] = theirs[f"{args.map}.found"][take[ok]]
        first = np.where(ok, first_detection(found, theirs[f"{args.map}.steps"]), -1)
        rows[label] = mse, first
        rows[label + ".ok"] = ok, ok
    steps = list(next(v for k, v in mine.items() if k.endswith(".steps")))
    say(f"n = {len(names)} faces (the search planner: {int(rows.get('search.ok', [np.zeros(0)])[0].sum())})")
    say("")
    say("| planner | " + " | ".join(f"MSE@{k}" for k in AT)
        + " | median strokes to 1st MTCNN detection [95 % CI] | s a painting, with replays |")
    say("|---|" + "---|" * (len(AT) + 2))
    for way in ("policy", "neutral", "greedy", "search"):
        if way not in rows:
            continue
        mse, first = rows[way]
        ok = rows.get(way + ".ok", (np.ones(len(names), bool),))[0]
        lo, hi = boot_ci(first[ok])
        sec = f"{mine[f'{way}.seconds'][0]:.2f}" if f"{way}.seconds" in mine else "—"
        say(f"| {way} | " + " | ".join(f"{mse[ok, steps.index(k)].mean():.5f}" for k in AT)
              + f" | {np.median(first[ok]):.0f} [{lo:.0f}, {hi:.0f}] | {sec} |")
    say("")
    say("| ratio of mean MSE [95 % CI] | " + " | ".join(f"@{k}" for k in AT) + " | 1st detection: Wilcoxon p |")
    say("|---|" + "---|" * (len(AT) + 1))
    for a, b in (("policy", "greedy"), ("policy", "search"), ("neutral", "policy")):
        if a not in rows or b not in rows:
            continue
        ok = rows.get(b + ".ok", rows.get(a + ".ok", (np.ones(len(names), bool),)))[0]
        cells = []
        for k in AT:
            r, lo, hi = ratio_ci(rows[a][0][ok, steps.index(k)], rows[b][0][ok, steps.index(k)])
            cells.append(f"{r:.3f} [{lo:.3f}, {hi:.3f}]")
        fa, fb = rows[a][1][ok], rows[b][1][ok]
        p = stats.wilcoxon(fa, fb).pvalue if np.any(fa != fb) else 1.0
        say(f"| {a} / {b} (n = {int(ok.sum())}) | " + " | ".join(cells) + f" | {p:.2g} |")
    print("\n".join(lines))
    return lines


def write_card(args: argparse.Namespace, tables: list[str]) -> None:
    """The policy's model card: what its network decides, how it was trained, the tables."""
    from brushbot.agent.placement.shortlist import MAP_UNTIL, SHORTLIST
    from brushbot.core.atomic import write_text
    from model_card import LICENCE

    pol = load_policy(args.policy)
    meta, ranker = pol.meta, pol.actor.placement.ranker
    cfg, history = meta.get("config", {}), meta.get("history", [])
    last = history[-1] if history else {}
    first = history[0] if history else {}
    horizon = pol.spec.max_steps * pol.spec.strokes_per_step
    size_mb = args.policy.stat().st_size / 1e6
    card = [
        f"# Policy `{args.policy.stem}` — reward `{pol.reward}`, shortlist placement",
        "",
        f"A learned ranker over the greedy planner's proposals (brushbot {meta.get('brushbot', '?')}; "
        f"`agent/placement/shortlist.py`, `agent/ranker.py`). File: {size_mb:.1f} MB.",
        "",
        "What the trained network decides: from stroke "
        f"{round(horizon * MAP_UNTIL)} on, for every bundle, which {SHORTLIST} of the 2,048 cell × direction "
        "proposals of the closed-form map are refined (the local rounds, then the exact round on the canvas) "
        "and so can be painted at all; the bundle then takes the best refined ones. Its "
        f"{ranker.parameter_count():,} parameters are the ranker's: the map's rating, normalised to the "
        "state's best, times a learned scale, plus a learned convolutional residual. It does not move, turn or "
        "size a stroke, and before that stroke the map picks as the greedy planner does on this 16² map (the "
        "default greedy planner reads a 32² one). The actor's head and "
        "feature layers around it are untrained and never run (a zero output layer).",
        "",
        "## Training",
        "",
        f"- command: `{args.train_command}`",
        f"- data: first {cfg.get('paintings', '?')} × {cfg.get('rounds', '?')} images of `faces/train` "
        f"({LICENCE})",
        f"- states: {meta.get('states', 0):,} canvases before a bundle (from stroke {round(horizon * MAP_UNTIL)}), "
        "every proposal labelled with its exact gain once refined, under the reward's own loss",
        f"- {cfg.get('epochs', '?')} epochs per round, Adam lr {cfg.get('lr', '?')}, batch {cfg.get('batch', '?')}, "
        f"listwise cross-entropy at temperature 0.05; every {cfg.get('hold_every', '?')}th painting held out",
        "- held-out paintings, the fraction of each state's best refined gain that the ranker's shortlist "
        f"holds: {first.get('val_listed', float('nan')):.3f} at its (neutral) start, "
        f"{last.get('val_listed', float('nan')):.3f} trained; its first choice "
        f"{first.get('val_top1', float('nan')):.3f} → {last.get('val_top1', float('nan')):.3f}",
        f"- wall time: {meta.get('minutes', float('nan')):.0f} min on {args.machine}",
        f"- seed: {meta.get('seed', '?')}",
        "",
        "## Validation (`faces/val`, 128², one pass, 200 strokes, plain MSE"
        + ("; the search planner's figures from the content-mask study's files)" if args.search else ")"),
        "",
        f"`{args.bench_command}`",
        "",
        *tables,
        "",
        "`neutral` is this policy with its ranker's residual zeroed (the ablation: it shortlists the map's own "
        "best). Learning matters when `neutral / policy` at 200 strokes is ≥ 1.10.",
        "",
        f"![ranker training curves](../../docs/images/curves-{args.policy.stem}.png)",
        "",
    ]
    write_text(args.card, "\n".join(card))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("paint")
    p.add_argument("--policy", type=Path, required=True)
    p.add_argument("--faces", type=Path, required=True)
    p.add_argument("--start", type=int, default=0)
    p.add_argument("--images", type=int, default=100)
    p.add_argument("--ways", default="policy,neutral,greedy",
                   help="policy, neutral (its ranker made neutral) and/or greedy (the greedy planner, same reward)")
    p.add_argument("--batch", type=int, default=25)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("-o", "--out", type=Path, required=True)
    a = sub.add_parser("analyse")
    a.add_argument("results", type=Path, nargs="+")
    a.add_argument("--map", default="imagenet", help="the study's weight map the policy's reward uses")
    a.add_argument("--greedy", type=Path, nargs="*", default=[])
    a.add_argument("--search", type=Path, nargs="*", default=[])
    a.add_argument("--card", type=Path, default=None, help="write the model card of --policy here")
    a.add_argument("--policy", type=Path, default=None)
    a.add_argument("--train-command", default="")
    a.add_argument("--bench-command", default="")
    a.add_argument("--machine", default="2-vCPU Intel Xeon, 24 GB, no GPU; torch 2.13.0 CPU")
    args = ap.parse_args()
    if args.cmd == "paint":
        paint(args)
        return
    tables = analyse(args)
    if args.card is not None:
        write_card(args, tables)


if __name__ == "__main__":
    main()
