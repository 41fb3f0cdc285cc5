"""What bounds the greedy planner: it, variants that each lift one of its limits, and the search
planner, on the same faces (128², one pass, continuous colour, 200 strokes; the greedy variants
under ``--reward``, l2 by default, the search under l2).

    python benchmarks/greedy_headroom.py --faces ../shared/data/faces/val --images 16
    python benchmarks/greedy_headroom.py --faces ../shared/data/faces/val --images 16 --reward cm-l1 \
        --only greedy,refined-top128,refined-map,search

Each variant changes one thing and is a measurement only (the greedy planner with its own placement):

- ``one stroke a bundle``: every bundle is one stroke (no bundling, no overlap rule in play);
- ``exact round of 81``: the exact round scores all 81 fine variants of a pick, not the best 9;
- ``exact gain map``: every cell × bin stroke of the map scored exactly on the canvas (the
  renderer's coverage, fitted colour) instead of in closed form: the best a learned map that
  predicts exact gains could rank;
- ``+ exact mutation rounds``: after the exact round, 3 rounds of 16 random variants of each pick
  (shift, turn, length; halving in size), scored exactly, as the search refines its best;
- ``picks ranked by refined exact gain``: every cell × direction rated by the exact gain it would
  have once refined by the local rounds and the exact round (the map's best length of that
  direction): the best a learned ranker of the map's proposals could do;
- ``picks where the search paints``: each bundle's cells and bins are those of the search
  planner's next strokes, refined as the greedy planner refines its own: the best a network
  imitating where the search paints could hand the greedy planner's rounds;
- ``search, straight``: the search planner with every candidate straight (no bends).

Prints MSE after 30/50/100/200 strokes (mean over the faces), the paired ratios of MSE@200 to the
search planner's and to the greedy planner's with bootstrap 95 % intervals, and seconds per
painting (batched). The greedy variants read the greedy planner's own map (32² cells; ``--grid 16``:
the policies' map).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch

from brushbot.core.brush import Brush
from brushbot.core.image_folder import list_images
from brushbot.evaluate.images import load_targets
from brushbot.planners.actions import chord_on_paper
from brushbot.planners.bundles import BundleSettings
from brushbot.planners.cells import cell_centres
from brushbot.planners.greedy.exact import straight_gains
from brushbot.planners.greedy.painter import GREEDY_GRID
from brushbot.planners.greedy.planner import GreedyPlanner
from brushbot.planners.greedy.proposals.bins import ANGLES, BINS, LENGTHS, bin_table, nearest_proposals
from brushbot.planners.greedy.proposals.gain_map import GainMap
from brushbot.planners.greedy.proposals.lines import unit_vectors
from brushbot.planners.greedy.proposals.selection import select_proposals
from brushbot.planners.greedy.refined import RefinedPlacement
from brushbot.planners.placement import Picks
from brushbot.planners.search import SearchPlanner
from brushbot.render.raster import blank, composite

AT = (30, 50, 100, 200)


class ExactGainMap(GainMap):
    """The gain map whose paint-time map is every cell × bin stroke's exact gain."""

    def rate(self, phi: torch.Tensor, view=None) -> torch.Tensor:
        if view is None:
            return super().rate(phi, view)
        g, dev = self.grid, str(phi.device)
        b, size = view.canvas.shape[0], view.canvas.shape[-1]
        mid = cell_centres(g, dev)[:, None].expand(g * g, BINS, 2)
        turn, length = bin_table(dev)[None].expand(g * g, BINS, 2).split(1, -1)
        unit = unit_vectors(turn)
        start, chord = chord_on_paper(mid, unit, length * (self.max_length / 2))
        end = start + chord * unit
        f = view.features
        gain = straight_gains(view.canvas, f.target, f.weight, start[None].expand(b, -1, -1, -1) * size,
                              end[None].expand(b, -1, -1, -1) * size, self.brush_width / 2 * size,
                              loss=f.score_loss, palette=f.palette)  # (B, g², BINS)
        return gain.permute(0, 2, 1).reshape(b, BINS, g, g)


class MutatingGainMap(GainMap):
    """The gain map whose exact round is followed by exact rounds of random variants around each
    pick's winner."""

    rounds, variants = 3, 16  # rounds, and random variants of each winner a round

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.gen = torch.Generator().manual_seed(0)

    def exact_best(self, cand: torch.Tensor, view):
        scale0 = torch.tensor([0.02, 0.02, 0.02, 0.08])  # middle x, y (canvas units), turn, length fraction
        best, chosen = super().exact_best(cand, view)
        for r in range(self.rounds):
            b, k, _ = best.shape
            kids = best[:, :, None] + torch.randn(b, k, self.variants, 4, generator=self.gen) * (scale0 * 0.5**r)
            kids[..., :2].clamp_(0.0, 1.0)
            kids[..., 3].clamp_(0.02, 1.0)
            best, chosen = super().exact_best(torch.cat([best[:, :, None], kids], 2), view)
        return best, chosen


def with_gain_map(gain_map: type[GainMap], **kwargs) -> type[RefinedPlacement]:
    """The refined placement reading ``gain_map(grid, max_length, brush_width, **kwargs)``."""

    class Placement(RefinedPlacement):
        def __init__(self, grid: int, max_length: float, brush_width: float = 0.05) -> None:
            super().__init__(grid, max_length, brush_width)
            self.propose = gain_map(grid, max_length, brush_width, **kwargs)

    return Placement


class RefinedPicks(RefinedPlacement):
    """The refined placement with every cell × direction (at the map's best length of it) rated by
    the exact gain it would have once refined as painting refines it: what a learned ranker of the
    map's proposals could at best rank by. About 2,000 refinements a bundle. With :attr:`top`,
    only the map's ``top`` best of them are refined (the rest are not candidates): what refining a
    short list costs and keeps."""

    top: int | None = None

    def pick(self, obs: torch.Tensor, k: int, view, **_) -> Picks:
        phi = self.propose.pixel_features(obs, view)
        gains = self.propose.rate(phi, view)
        b, g = gains.shape[0], gains.shape[-1]
        n_len = len(LENGTHS)
        best_gain, best_len = gains.view(b, ANGLES, n_len, g * g).max(2)
        bins = (torch.arange(ANGLES).view(1, ANGLES, 1) * n_len + best_len).reshape(b, -1)
        cells = torch.arange(g * g).repeat(ANGLES).expand(b, -1)
        if self.top is None:
            refined = torch.cat([self.propose.refined_gains(phi, c, n, view)
                                 for c, n in zip(cells.split(g * g, 1), bins.split(g * g, 1), strict=True)], 1)
        else:
            short = best_gain.reshape(b, -1).topk(self.top, -1).indices
            refined = torch.full((b, ANGLES * g * g), -1e9)
            refined.scatter_(1, short, self.propose.refined_gains(phi, cells.gather(1, short), bins.gather(1, short),
                                                                  view))
        score = torch.full((b, BINS, g * g), -1e9)
        score.scatter_(1, bins.view(b, ANGLES, g * g), refined.view(b, ANGLES, g * g))
        cells, bins = select_proposals(score.view(b, BINS, g, g), k, max_length=self.max_length)
        centre, turn, length, chosen = self.propose.refine(phi, cells, bins, view)
        return Picks(cells, centre, [], turn=turn, length=length, chosen=chosen)


def refined_top(top: int) -> type[RefinedPlacement]:
    return type(f"RefinedTop{top}", (RefinedPicks,), {"top": top})


class SearchPicks(RefinedPlacement):
    """The refined placement with each bundle's cells and bins taken from the search planner's next
    ``k`` strokes on the canvas now (their middles' cells, nearest direction and length bins), then
    refined as the greedy planner refines its own: what a network that learned exactly where the
    search paints would hand the local rounds."""

    def pick(self, obs: torch.Tensor, k: int, view, **_) -> Picks:
        ctrl = SearchPlanner(loss="l2").plan(view.features.target, k, Brush(), canvas=view.canvas).ctrl
        cells, bins = nearest_proposals(ctrl, self.propose.grid, self.max_length)
        centre, turn, length, chosen = self.propose.refine(self.propose.pixel_features(obs, view), cells, bins, view)
        return Picks(cells, centre, [], turn=turn, length=length, chosen=chosen)


class StraightSearch(SearchPlanner):
    """The search planner with every candidate and mutation straight."""

    @staticmethod
    def _straighten(ctrl: torch.Tensor) -> torch.Tensor:
        return torch.stack([ctrl[..., 0, :], (ctrl[..., 0, :] + ctrl[..., 2, :]) / 2, ctrl[..., 2, :]], -2)

    def _random(self, *args, **kwargs) -> torch.Tensor:
        return self._straighten(super()._random(*args, **kwargs))

    def _mutate(self, *args, **kwargs) -> torch.Tensor:
        return self._straighten(super()._mutate(*args, **kwargs))


#: Short name → what the table calls it.
VARIANTS = {
    "greedy": "greedy",
    "one-stroke": "greedy, one stroke a bundle",
    "exact-81": "greedy, exact round of 81",
    "exact-map": "greedy, exact gain map",
    "mutations": "greedy + exact mutation rounds",
    "refined-map": "greedy, picks ranked by refined exact gain",
    "refined-top64": "greedy, the map's best 64 ranked so",
    "refined-top256": "greedy, the map's best 256 ranked so",
    "refined-top128": "greedy, the map's best 128 ranked so",
    "refined-top512": "greedy, the map's best 512 ranked so",
    "refined-top1024": "greedy, the map's best 1024 ranked so",
    "refined-top2048": "greedy, the map's best 2048 ranked so",
    "search-picks": "greedy, picks where the search paints",
    "search": "search",
    "search-straight": "search, straight",
}


#: The greedy variants' placements (the rest paint with the greedy planner's own).
PLACEMENTS: dict[str, type[RefinedPlacement]] = {
    "exact-81": with_gain_map(GainMap, exact_candidates=81),
    "exact-map": with_gain_map(ExactGainMap),
    "mutations": with_gain_map(MutatingGainMap),
    "refined-map": RefinedPicks,
    **{f"refined-top{n}": refined_top(n) for n in (64, 128, 256, 512, 1024, 2048)},
    "search-picks": SearchPicks,
}


def planner(name: str, reward: str, grid: int = GREEDY_GRID):
    """What a variant paints with: the search planner, or the greedy planner with that variant's
    placement (its public parameters, no patching)."""
    if name in ("search", "search-straight"):  # not "search-picks": the greedy planner handed the search's picks
        return (StraightSearch if name == "search-straight" else SearchPlanner)(loss="l2")
    if name == "one-stroke":
        return GreedyPlanner(reward, BundleSettings(late_bundle=1, middle_bundle=1), grid=grid)
    return GreedyPlanner(reward, grid=grid, placement=PLACEMENTS.get(name, RefinedPlacement))


def curve(ctrl: torch.Tensor, rgb: torch.Tensor, targets: torch.Tensor, brush: Brush) -> np.ndarray:
    """MSE per painting ``(B, len(AT))`` after each of :data:`AT` strokes, replaying the plan."""
    canvas = blank(*targets.shape[:1], *targets.shape[2:])
    out, done = [], 0
    for n in AT:
        canvas = composite(canvas, ctrl[:, done:n], rgb[:, done:n], brush)
        done = n
        out.append(((canvas - targets) ** 2).mean((1, 2, 3)))
    return torch.stack(out, 1).numpy()


def ratio_ci(a: np.ndarray, b: np.ndarray, reps: int = 2000) -> tuple[float, float, float]:
    rng = np.random.default_rng(0)
    idx = rng.integers(0, len(a), (reps, len(a)))
    boot = a[idx].mean(1) / b[idx].mean(1)
    return float(a.mean() / b.mean()), float(np.percentile(boot, 2.5)), float(np.percentile(boot, 97.5))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--faces", type=Path, required=True, help="folder of face photos (faces/val)")
    ap.add_argument("--images", type=int, default=16)
    ap.add_argument("--reward", default="l2", help="the greedy variants' reward (l2, l1, cm-l2, cm-l1)")
    ap.add_argument("--grid", type=int, default=GREEDY_GRID, help="cells per side of the greedy variants' map")
    ap.add_argument("--only", default="", help=f"comma-separated variants to run: {', '.join(VARIANTS)} (default: all)")
    args = ap.parse_args()
    targets = load_targets(list_images(args.faces, args.images), 128)
    brush = Brush()
    chosen = [v for v in VARIANTS if not args.only or v in args.only.split(",")]
    results: dict[str, tuple[np.ndarray, float]] = {}
    for name in chosen:
        t = time.perf_counter()
        plan = planner(name, args.reward, args.grid).plan(targets, 200, brush)
        seconds = (time.perf_counter() - t) / len(targets)
        results[name] = (curve(plan.ctrl, plan.rgb, targets, brush), seconds)
        print(f"done: {VARIANTS[name]} ({seconds:.2f} s a painting)", flush=True)
    print(f"\n{len(targets)} faces from {args.faces}, 128², greedy reward {args.reward} on a {args.grid}² map, "
          f"torch threads {torch.get_num_threads()}")
    head = " ".join(f"{f'MSE@{n}':>9s}" for n in AT)
    print(f"{'planner':42s} {head} {'÷ search @200 [95 % CI]':>26s} {'÷ greedy @200 [95 % CI]':>26s} "
          f"{'s/painting':>11s}")
    refs = [results.get("search"), results.get("greedy")]
    for name, (mse, seconds) in results.items():
        cells = " ".join(f"{m:9.5f}" for m in mse.mean(0))
        rel = ["" if ref is None else "{:.3f} [{:.3f}, {:.3f}]".format(*ratio_ci(mse[:, -1], ref[0][:, -1]))
               for ref in refs]
        print(f"{VARIANTS[name]:42s} {cells} {rel[0]:>26s} {rel[1]:>26s} {seconds:11.2f}")


if __name__ == "__main__":
    main()
