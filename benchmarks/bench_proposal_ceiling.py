"""How good can a proposal-map policy (`--direction proposed`) be? Paint with the *exact* gains of
its whole proposal set (every cell, direction and length of agent/proposals.py, each stroke
scored exactly on the canvas), the best proposals per bundle as the actor would take them, and
compare with the search planner and a bundled policy on the same faces (128², 200 strokes).

A learned map can at best match the exact one, so this is the ceiling of that design before the
head's refinements. Slow (every bundle scores ~6000 strokes exactly): a few faces only.
Run: `python benchmarks/bench_proposal_ceiling.py --faces ../shared/data/faces/val --images 4`.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import torch

from brushbot.agent.actions import decode
from brushbot.agent.proposals import BINS, proposal_actions, select_proposals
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


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--faces", type=Path, required=True)
    ap.add_argument("--images", type=int, default=4)
    ap.add_argument("--strokes", type=int, default=200)
    ap.add_argument("--policy", default="cm-l1")
    args = ap.parse_args()
    targets = load_folder(args.faces, 128, limit=args.images).float() / 255
    from brushbot.agent.observation import MASK_SHORT_SIDE
    from brushbot.perception.content_mask import content_masks

    masks = content_masks(targets, short_side=MASK_SHORT_SIDE)
    brush = Brush()
    rows = []
    for loss in ("l2", "cm-l1"):
        t = time.perf_counter()
        canvas = exact_proposals(targets, masks if loss.startswith("cm-") else None, loss, args.strokes, 5, brush)
        rows.append((f"exact proposals, {loss} gains, 5 per bundle", float(mse(canvas, targets).mean()),
                     (time.perf_counter() - t) / len(targets)))
    for loss in ("l2", "cm-l1"):
        t = time.perf_counter()
        plan = SearchPlanner(loss=loss).plan(targets, args.strokes, brush, masks=masks)
        seconds = (time.perf_counter() - t) / len(targets)
        rows.append((f"search {loss}", float(mse(plan.canvas, targets).mean()), seconds))
    planner = PolicyPlanner.from_name(args.policy)
    t = time.perf_counter()
    canvas = planner.plan(targets, args.strokes, brush, masks=masks).canvas
    rows.append((f"policy {args.policy}", float(mse(canvas, targets).mean()), (time.perf_counter() - t) / len(targets)))
    base = rows[2][1]
    print(f"torch threads: {torch.get_num_threads()}; {len(targets)} images from {args.faces}, {args.strokes} "
          f"strokes, 128², no tiling; {GRID}² cells × {BINS} proposals")
    print(f"{'painter':44s} {'MSE':>8s} {'× search l2':>12s} {'s/image':>9s}")
    for name, m, s in rows:
        print(f"{name:44s} {m:8.5f} {m / base:12.2f} {s:9.2f}")


if __name__ == "__main__":
    main()
