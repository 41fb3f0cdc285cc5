"""Write a policy's model card from measurements: validation MSE at 10/30/100/200 strokes, the
same with the network's output made neutral (the ablation that says whether what it learned
matters), its training run (command, data, steps, wall time, machine) and the data licence.

Usage: ``python tools/model_card.py weights/policies/cm-l1.pt --run RUN_DIR
--val ../shared/data/faces/val --images 200 --command "..."``
"""

from __future__ import annotations

import argparse
import csv
import platform
import time
from pathlib import Path

import torch

from brushbot.agent.actor import neutral_actor
from brushbot.agent.policy_file import LoadedPolicy, load_policy
from brushbot.core.atomic import write_text
from brushbot.learning.data import load_folder
from brushbot.planners.bundles.rollout import (
    LATE_FROM,
    MIDDLE_FROM,
    bundle_sizes,
    exact_start,
    mse_curve,
    paint_bundles,
    paint_settings,
)

STROKES = (10, 30, 100, 200)
LICENCE = ("Trained on `faces/train` of the developers' data folder: CelebA-derived face crops, "
           "distributed for non-commercial research use only. The weights are shared for research; "
           "check the CelebA terms before any other use.")


#: The ways :func:`measure` paints: the trained bundles throughout; as ``brushbot paint`` paints
#: (:func:`~brushbot.planners.bundles.rollout.paint_settings`); and so with the head's output neutral.
WAYS = ("trained", "painted", "neutral")


def measure(policy_path: Path, val: Path, images: int,
            ways: tuple[str, ...] = ("trained",)) -> list[tuple[dict[int, float], float]]:
    """MSE at each checkpoint and the painting time, once per way of painting in ``ways``
    (:data:`WAYS`). The images and their content masks are loaded once for all."""
    if unknown := set(ways) - set(WAYS):
        raise ValueError(f"unknown ways of painting: {sorted(unknown)}")
    pol = load_policy(policy_path)
    targets = load_folder(val, 128, limit=images).float() / 255
    masks = None
    if pol.spec.use_mask:
        from brushbot.perception.content_mask import content_masks

        masks = content_masks(targets)
    results = []
    for way in ways:
        strokes = max(STROKES)
        settings = (paint_settings(strokes, pol.spec, pol.actor.placement) if way != "trained"
                    else {"sizes": bundle_sizes(strokes, pol.spec)})
        actor = neutral_actor(pol.actor) if way == "neutral" else pol.actor
        start = time.perf_counter()
        with torch.inference_mode():
            out = mse_curve(actor, targets, pol.spec, STROKES, reward=pol.reward, masks=masks, **settings)
        results.append((out, time.perf_counter() - start))
    return results


def placement_file(placement: object) -> str:
    """The source file of a placement strategy, as the card names it (``planners/greedy/refined.py``)."""
    return type(placement).__module__.removeprefix("brushbot.").replace(".", "/") + ".py"


def network_decides(pol: LoadedPolicy) -> str:
    """One honest sentence on what the policy's network chooses at paint time."""
    placement = pol.actor.placement.name
    if not pol.actor.head_acts():
        return (f"nothing: its head's output layer is zero, so every stroke is the `{placement}` placement's own "
                "(`brushbot paint --planner greedy` paints the same strokes with no network).")
    trained = sum(p.numel() for p in pol.actor.parameters())
    return (f"for every stroke the `{placement}` placement picks, its network ({trained:,} parameters) gives the "
            "offset of its middle, its turn, length, bend and shift.")


def run_summary(run: Path) -> dict[str, str]:
    rows = list(csv.DictReader(open(run / "log.csv"))) if (run / "log.csv").exists() else []
    last = rows[-1] if rows else {}
    return {"updates": last.get("updates", "?"), "env_steps": last.get("env_steps", "?"),
            "minutes": f"{float(last.get('seconds', 'nan')) / 60:.1f}" if last else "?"}


def replace_validation(card: list[str], fresh: list[str]) -> list[str]:
    """``card``'s lines with its validation section (from its heading to the painting-time line)
    replaced by ``fresh``'s."""
    def section(lines: list[str]) -> tuple[int, int]:
        start = next(i for i, t in enumerate(lines) if t.startswith("## Validation"))
        end = next(i for i in range(start, len(lines)) if lines[i].startswith("Painting all"))
        return start, end + 1

    a, b = section(card)
    c, d = section(fresh)
    return card[:a] + fresh[c:d] + card[b:]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("policy", type=Path)
    ap.add_argument("--run", type=Path, help="the training run's folder (its log.csv)")
    ap.add_argument("--remeasure", action="store_true",
                    help="keep the existing card and replace only its validation section (after a paint-time change)")
    ap.add_argument("--val", type=Path, required=True)
    ap.add_argument("--images", type=int, default=200)
    ap.add_argument("--command", default="")
    ap.add_argument("--base", default="", help="what the run was fine-tuned from")
    ap.add_argument("--data", default="faces/train")
    ap.add_argument("--machine", default="", help="how to describe the training machine")
    ap.add_argument("--best", action="store_true", help="the policy is the run's best validated (best-policy.pt)")
    args = ap.parse_args()
    if not args.remeasure and args.run is None:
        ap.error("--run is required (or --remeasure an existing card)")
    pol = load_policy(args.policy)
    finish = pol.actor.placement.finish_sharpness(pol.spec.use_mask)
    runs = measure(args.policy, args.val, args.images, WAYS)
    (scores, seconds), (painted, painted_seconds), (neutral, _) = runs
    change = painted[200] / neutral[200] - 1.0
    horizon = pol.spec.max_steps * pol.spec.strokes_per_step
    middle, late = paint_bundles(pol.actor.placement)
    s = run_summary(args.run) if args.run else {}
    size_mb = args.policy.stat().st_size / 1e6
    lines = [
        f"# Policy `{args.policy.stem}` — reward `{pol.reward}`",
        "",
        f"Model-based DDPG painter (brushbot {pol.meta.get('brushbot', '?')}), "
        f"{pol.spec.strokes_per_step} strokes per "
        f"step, trained for {pol.spec.max_steps} steps (= {pol.spec.max_steps * pol.spec.strokes_per_step} strokes), "
        f"64² observations, paper brush (width {pol.spec.brush.width:g}, length ≤ {pol.spec.brush.max_length:g} of the "
        f"canvas), white canvas. Content mask as input: {'yes' if pol.spec.use_mask else 'no'}. "
        f"Stroke placement: `{pol.actor.placement.name}` (`{placement_file(pol.actor.placement)}`). "
        f"File: {size_mb:.1f} MB.",
        "",
        f"What the trained network decides: {network_decides(pol)}",
        "",
        "## Training",
        "",
        f"- command: `{args.command}`" if args.command else "- command: see docs/TRAINING.md",
        f"- data: `{args.data}` ({LICENCE})",
        f"- fine-tuned from: {args.base}" if args.base else "- trained from scratch",
        f"- updates: {s.get('updates', '?')}, environment steps: {s.get('env_steps', '?')}, "
        f"wall time: {s.get('minutes', '?')} min (this run)",
        f"- this policy: the run's weights after {pol.meta.get('updates', '?')} updates"
        + (" (its best validated, `best-policy.pt`)" if args.best else ""),
        f"- machine: {args.machine or pol.meta.get('machine', platform.machine())}",
        f"- seed: {pol.meta.get('seed', '?')}",
        "",
        f"## Validation (`faces/val`, first {args.images} images, 128², no tiling, plain MSE)",
        "",
        "| strokes | " + " | ".join(str(n) for n in STROKES) + " |",
        "|---|" + "---|" * len(STROKES),
        "| MSE | " + " | ".join(f"{scores.get(n, float('nan')):.4f}" for n in STROKES) + " |",
        f"| MSE as `brushbot paint` paints ({middle} strokes per bundle from stroke "
        f"{round(horizon * MIDDLE_FROM)} and {late} from stroke {round(horizon * LATE_FROM)} on"
        + (f", exact fine round from stroke {exact_start(pol.spec)}" if pol.actor.placement.exact_round else "")
        + (f", cell-choice sharpness {finish:g} in the finishing half" if finish is not None else "") + ") | "
        + " | ".join(f"{painted.get(n, float('nan')):.4f}" for n in STROKES) + " |",
        "| the same with the network's output neutral (ablation: its output layer zeroed) | "
        + " | ".join(f"{neutral.get(n, float('nan')):.4f}" for n in STROKES) + " |",
        "",
        f"Learning matters? As painted, the trained network's decisions change the MSE at 200 strokes by "
        f"{change:+.1%} against its neutral output (the target: at least 10 % lower).",
        "",
        f"Painting all {args.images} images to 200 strokes took {seconds:.1f} s in one batch as trained "
        f"({seconds / args.images * 1000:.0f} ms per painting), {painted_seconds:.1f} s as `brushbot paint` paints "
        f"({painted_seconds / args.images * 1000:.0f} ms), on {torch.get_num_threads()} CPU threads.",
        "",
    ]
    out = args.policy.with_suffix(".md")
    if args.remeasure:
        lines = replace_validation(out.read_text().split("\n"), lines)
    write_text(out, "\n".join(lines))
    print(out)
    print("\n".join(lines[-6:]))


if __name__ == "__main__":
    main()
