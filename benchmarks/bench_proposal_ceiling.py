"""How good can a proposal-map policy (`--direction proposed`) be? Paint with the *exact* gains of
its whole proposal set (every cell, direction and length of agent/proposals.py, each stroke
scored exactly on the canvas), the best proposals per bundle as the actor would take them, and
compare with the search planner and a bundled policy on the same faces (128², 200 strokes).

A learned map can at best match the exact one, so this is the ceiling of that design before the
head's refinements. Slow (every bundle scores ~6000 strokes exactly): a few faces only; `--no-exact`
leaves those rows out. A row with no learning at all shows how far line means alone get: each
proposal's L2 gain computed from the means of the error², the target² and the target along its
line (the structure the learned map has), on features pooled to 32². A last one paints with the
fine map of `--direction refined` and its local round (agent/proposals.py) through an actor whose
head changes nothing: what that mode has before any learning.
Run: `python benchmarks/bench_proposal_ceiling.py --faces ../shared/data/faces/val --images 4`.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import torch
import torch.nn.functional as F

from brushbot.agent.actions import decode
from brushbot.agent.proposals import (
    ANGLES,
    BINS,
    LENGTHS,
    LINE_SAMPLES,
    length_counts,
    line_points,
    proposal_actions,
    select_proposals,
)
from brushbot.core.brush import Brush
from brushbot.learning.data import load_folder
from brushbot.objectives.losses import mse
from brushbot.planners.policy import PolicyPlanner
from brushbot.planners.scoring import stroke_gains
from brushbot.planners.search import SearchPlanner
from brushbot.render.fitted import composite_fitted
from brushbot.render.raster import blank

GRID = 16


def exact_proposals(targets: torch.Tensor, masks: torch.Tensor | None, loss: str, strokes: int,
                    k: int, brush: Brush) -> torch.Tensor:
    """Paint with the best ``k`` proposals per bundle by their exact gains; the final canvases."""
    b = len(targets)
    cells = torch.arange(GRID * GRID).repeat_interleave(BINS)
    bins = torch.arange(BINS).repeat(GRID * GRID)
    ctrl = decode(proposal_actions(cells[None], bins[None], GRID, brush.max_length), brush)[0]
    canvas = blank(b, *targets.shape[-2:])
    with torch.no_grad():
        for _ in range(-(-strokes // k)):
            gain, _ = stroke_gains(ctrl[None].expand(b, -1, 3, 2), canvas, targets, masks, loss, brush)
            gmap = gain.view(b, GRID, GRID, BINS).permute(0, 3, 1, 2)  # the map a perfect actor would see
            c, bn = select_proposals(gmap, k)
            canvas, _ = composite_fitted(canvas, ctrl[c * BINS + bn], targets, brush)
    return canvas


def line_mean_gains(canvas: torch.Tensor, targets: torch.Tensor, brush: Brush, pool: int = 4) -> torch.Tensor:
    """L2 gain map ``(B, BINS, g, g)`` of a hard stroke painted with the mean target colour,
    n·(mean e² − Σ_c var y_c), from means along each proposal's line of features pooled ``pool``×."""
    b = len(targets)
    feats = torch.cat([((canvas - targets) ** 2).sum(1, keepdim=True), (targets**2).sum(1, keepdim=True), targets], 1)
    phi = F.avg_pool2d(feats, pool)
    pts = line_points(GRID, brush.max_length, str(targets.device))
    v = F.grid_sample(phi, pts.view(1, 1, -1, 2).expand(b, 1, -1, 2), align_corners=False)
    v = v.view(b, 5, GRID * GRID, ANGLES, LINE_SAMPLES).cumsum(-1)
    m = torch.stack([v[..., n - 1] / n for n in length_counts()], -1).flatten(3)  # (B, 5, g², BINS)
    gain = (m[:, 0] - m[:, 1] + (m[:, 2:] ** 2).sum(1)) * torch.tensor(LENGTHS).repeat(ANGLES)
    return gain.transpose(1, 2).reshape(b, BINS, GRID, GRID)


def line_mean_painting(targets: torch.Tensor, strokes: int, k: int, brush: Brush) -> torch.Tensor:
    canvas = blank(len(targets), *targets.shape[-2:])
    with torch.no_grad():
        for _ in range(-(-strokes // k)):
            c, bn = select_proposals(line_mean_gains(canvas, targets, brush), k)
            ctrl = decode(proposal_actions(c, bn, GRID, brush.max_length), brush)
            canvas, _ = composite_fitted(canvas, ctrl, targets, brush)
    return canvas


def _neutral_refined(targets: torch.Tensor, masks: torch.Tensor, strokes: int) -> tuple[str, float, float]:
    """Paint one at a time with a refined actor (cm mask observed, as cm-l1) whose head outputs
    exactly "as proposed": the fine map and its local round alone."""
    from brushbot.agent.actor import Actor
    from brushbot.agent.observation import EnvSpec
    from brushbot.agent.rollout import rollout

    spec = EnvSpec(use_mask=True)
    actor = Actor(spec.strokes_per_step, 16, spec.obs_size, spec.actor_channels, direction="refined",
                  map_features=0).eval()
    with torch.no_grad():
        actor.head[2].weight.zero_()
        actor.head[2].bias.zero_()
    steps = -(-strokes // spec.strokes_per_step)
    rollout(actor, targets[:1], spec, steps=2, masks=masks[:1])  # warm-up
    t = time.perf_counter()
    per = [rollout(actor, targets[i : i + 1], spec, steps=steps, masks=masks[i : i + 1])[2]
           for i in range(len(targets))]
    return ("refined map + local round, no learning", float(mse(torch.cat(per), targets).mean()),
            (time.perf_counter() - t) / len(targets))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--faces", type=Path, required=True)
    ap.add_argument("--images", type=int, default=4)
    ap.add_argument("--strokes", type=int, default=200)
    ap.add_argument("--policy", default="cm-l1")
    ap.add_argument("--no-exact", action="store_true", help="leave out the (slow) exact-proposal rows")
    args = ap.parse_args()
    targets = load_folder(args.faces, 128, limit=args.images).float() / 255
    from brushbot.perception.content_mask import content_masks

    masks = content_masks(targets)
    brush = Brush()
    rows = []
    for loss in () if args.no_exact else ("l2", "cm-l1"):
        t = time.perf_counter()
        canvas = exact_proposals(targets, masks if loss.startswith("cm-") else None, loss, args.strokes, 5, brush)
        rows.append((f"exact proposals, {loss} gains, 5 per bundle", float(mse(canvas, targets).mean()),
                     (time.perf_counter() - t) / len(targets)))
    for loss in ("l2", "cm-l1"):
        t = time.perf_counter()
        plan = SearchPlanner(loss=loss).plan(targets, args.strokes, brush, masks=masks)
        seconds = (time.perf_counter() - t) / len(targets)
        rows.append((f"search {loss}", float(mse(plan.canvas, targets).mean()), seconds))
    line_mean_painting(targets[:1], 10, 5, brush)  # warm-up
    t = time.perf_counter()
    per = [line_mean_painting(targets[i : i + 1], args.strokes, 5, brush) for i in range(len(targets))]
    rows.append(("line means, no learning, one at a time", float(mse(torch.cat(per), targets).mean()),
                 (time.perf_counter() - t) / len(targets)))
    rows.append(_neutral_refined(targets, masks, args.strokes))
    planner = PolicyPlanner.from_name(args.policy)
    t = time.perf_counter()
    per = [planner.plan(targets[i : i + 1], args.strokes, brush, masks=masks[i : i + 1]).canvas
           for i in range(len(targets))]
    rows.append((f"policy {args.policy}, one at a time", float(mse(torch.cat(per), targets).mean()),
                 (time.perf_counter() - t) / len(targets)))
    base = next(m for name, m, _ in rows if name == "search l2")
    print(f"torch threads: {torch.get_num_threads()}; {len(targets)} images from {args.faces}, {args.strokes} "
          f"strokes, 128², no tiling; {GRID}² cells × {BINS} proposals")
    print(f"{'painter':44s} {'MSE':>8s} {'× search l2':>12s} {'s/image':>9s}")
    for name, m, s in rows:
        print(f"{name:44s} {m:8.5f} {m / base:12.2f} {s:9.2f}")


if __name__ == "__main__":
    main()
