"""Stroke proposals: a dense map of predicted gains over a discrete set of strokes.

The error-weighted random cell choice left the actor's head to find a good stroke from one
cell's features, and its strokes were worth less than a handful of random candidates scored
exactly. A proposal map instead predicts, for every grid cell and every one of :data:`BINS`
straight strokes centred there (:data:`ANGLES` directions × :data:`LENGTHS`), how much that stroke
would lower the loss — what the search planner finds by scoring hundreds of candidates, here one
forward pass. The actor paints the best proposals, and its DDPG-trained head refines each one
(offset, turn, length, bend). The map is a closed-form prior plus a correction that can be
trained by regression on exact gains (``learning/proposal_loss.py``).

Its ceiling (``benchmarks/bench_proposal_ceiling.py``: the exact gains of this set, top 5 per
bundle, 4 faces/val at 128², 200 strokes) is MSE 0.00313 with L2 gains and 0.00570 with cm-l1
gains, against 0.00169 / 0.00277 for the search planner. A map regressed on exact gains stayed
far from them on this CPU budget; session 5's cm-l1 kept the map at its closed-form prior
(:class:`ProposalMap`) and learned the refinements (docs/TRAINING.md, session 5).

A *fine* map (``direction="refined"``, session 6) rates the same set better and then refines
each pick before the head sees it: features at the observation's full resolution blurred to the
brush's width (a line's mean of them is then a mean over the stroke's band, not over one thin
line), areas with the round ends counted (short strokes were under-rated), and two local rounds
that rate nearby strokes of every pick — :data:`LOCAL_VARIANTS` shifted, turned, of any of
:func:`local_lengths`, then finer ones around the best — the same closed-form way and keep the
best. With no learning at all (head neutral, cm-l1 mask weighting) this painted 16 faces/val
to MSE 0.0032 at 200 strokes against 0.0120 for the coarse map (the search planner: about 0.002;
docs/TRAINING.md, session 6).

Session 7 measured where its choices still lost to the search and fixed that: a bundle's picks
never overlap (:func:`select_proposals`: their gains were each counted as if painted alone);
lines past the picture's border are rated by their part on it, which is what gets painted
(``closed_form_gain(…, inside)``, ``agent.actions.chord_on_paper``); a painting's features come
from its full-resolution canvas (:class:`CanvasFeatures`); a shorter proposal length, and local
rounds that reach over the round ends. With a neutral head that is MSE 0.0025 at 200 strokes
on 8 faces/val (docs/TRAINING.md, session 7).

At paint time (session 8) the finer local round hands its best-rated variants of each pick to
an exact scorer (``agent/exact.py``: the renderer's coverage on the full-size canvas): the
closed form finds the right neighbourhood but misjudges its members against each other
(16 faces/val, cm-l1, MSE at 200 strokes 0.00261 → 0.00243; docs/TRAINING.md, session 8).
"""

from __future__ import annotations

import warnings

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from brushbot.agent.actions import chord_on_paper
from brushbot.agent.cells import cell_centres
from brushbot.agent.exact import ChosenStrokes, straight_gains
from brushbot.agent.resample import downsample
from brushbot.render.cache import cached_tensors

#: Directions over half a turn: a straight stroke centred on a point and its reverse are the same.
ANGLES = 8
#: Stroke lengths as fractions of the brush's limit. The shortest (session 7) is for the late
#: details, where the search planner's best strokes are a tenth of the canvas long or less.
LENGTHS = (1.0, 0.6, 0.3, 0.15)
BINS = ANGLES * len(LENGTHS)
#: The head is told a proposal's bin as one of this many lengths per direction (the shortest ones
#: share the last), the layout the bundled policies were trained with: it also gets the exact
#: length, so nothing is lost, and the head's input does not depend on LENGTHS.
HEAD_LENGTHS = 3
HEAD_BINS = ANGLES * HEAD_LENGTHS


def head_bins(bins: torch.Tensor) -> torch.Tensor:
    """The head's bin number (of :data:`HEAD_BINS`) of proposal bins."""
    n = len(LENGTHS)
    return torch.div(bins, n, rounding_mode="floor") * HEAD_LENGTHS + (bins % n).clamp(max=HEAD_LENGTHS - 1)


def widen_bins(state: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """A state dict saved when a proposal map had fewer :data:`LENGTHS` per direction, made to fit
    today's: the new lengths' prior scale 1 and learned bias 0, which is what a new map starts
    with (the bundled policies' maps are their prior, scale 1, unchanged by training)."""
    out = dict(state)
    for key, fill in (("propose.prior_scale", 1.0), ("propose.bin_bias", 0.0)):
        v = out.get(key)
        if v is None or v.shape[0] == BINS or v.shape[0] % ANGLES:
            continue
        old = v.view(ANGLES, v.shape[0] // ANGLES, *v.shape[1:])
        pad = torch.full((ANGLES, len(LENGTHS) - old.shape[1], *v.shape[1:]), fill, dtype=v.dtype)
        out[key] = torch.cat([old, pad], 1).reshape(BINS, *v.shape[1:])
    return out


@cached_tensors(maxsize=8)
def _bin_table(device: str) -> torch.Tensor:
    """``(BINS, 2)``: each bin's direction (fraction of a full turn) and length fraction."""
    turn = (torch.arange(BINS) // len(LENGTHS)).float() / (2 * ANGLES)
    length = torch.tensor(LENGTHS).repeat(ANGLES)
    return torch.stack([turn, length], -1).to(device)


def bin_turn_length(bins: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Direction (fraction of a full turn) and length fraction ``(..., 1)`` of proposal bins."""
    return _bin_table(str(bins.device))[bins].split(1, -1)


def select_proposals(gains: torch.Tensor, k: int, suppress: int = 1, explore: float | torch.Tensor = 0.0,
                     generator: torch.Generator | None = None,
                     max_length: float = 0.5) -> tuple[torch.Tensor, torch.Tensor]:
    """The ``k`` best proposals of a map ``(B, BINS, g, g)``, one per cell (its best bin),
    greedily, each pick ruling out the cells whose best strokes would overlap its own
    (:func:`overlap_table`) or that lie within ``suppress`` cells: flat cells ``(B, k)`` and
    their bins ``(B, k)``.

    The gains are each stroke's alone; two strokes of one bundle that overlap share pixels, so
    the second's gain was counted twice (measured: bundles of long early strokes piled onto one
    spot; ruling overlaps out lowered the MSE after 30 strokes by a quarter, docs/TRAINING.md,
    session 7). Choosing among all bins of a cell rather than its best alone measured the same
    (8 faces/val) at several times the cost.

    ``explore`` > 0 adds Gumbel noise to each cell's best gain, scaled by ``explore`` × the map's
    best (gains shrink as a painting fills in, so a fixed scale would swamp the late ones): the
    trainer's exploration. Painting is greedy (0). A tensor ``(B, 1)`` gives each map its own.
    ``max_length`` (canvas units) is the brush's, which sets the proposals' lengths.
    """
    b, _, g, _ = gains.shape
    best, arg = gains.flatten(2).max(1)  # (B, g²) per cell: its best bin
    score = best
    if isinstance(explore, torch.Tensor) or explore > 0:
        u = torch.rand(score.shape, generator=generator, device=score.device).clamp(1e-9, 1 - 1e-9)
        scale = explore * best.amax(1, keepdim=True).clamp_min(1e-6)
        score = score - scale * torch.log(-torch.log(u))
    clash, rel = (t.numpy() for t in overlap_table(g, suppress, "cpu", max_length))
    # the greedy picks one after another in numpy: a few small operations per pick, each a
    # fraction of a torch operation's fixed cost (measured: 0.2 against 0.7 ms for 20 picks)
    score_np = score.detach().cpu().numpy().copy()
    arg_np = arg.cpu().numpy()
    rows = np.arange(b)
    picks = np.empty((b, k), dtype=np.int64)
    for i in range(k):
        cell = score_np.argmax(1)  # (B,)
        picks[:, i] = cell
        ruled = clash[arg_np[rows, cell][:, None], arg_np, rel[cell]]  # (B, g²): clash with this pick
        score_np[ruled] = -1e9
    cells = torch.from_numpy(picks).to(gains.device)
    return cells, arg.gather(1, cells)


#: Two proposals overlap when their chords come closer than this (canvas units): the brush's
#: width and a third (of 0.04 … 0.13, measured best on 8 faces/val for cm-l1 and l2).
OVERLAP_DISTANCE = 0.065


def _point_segment(p: torch.Tensor, a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    ab = b - a
    t = (((p - a) * ab).sum(-1) / (ab * ab).sum(-1).clamp_min(1e-12)).clamp(0.0, 1.0)
    return (p - (a + t[..., None] * ab)).norm(dim=-1)


def segment_distance(a1: torch.Tensor, b1: torch.Tensor, a2: torch.Tensor, b2: torch.Tensor) -> torch.Tensor:
    """Shortest distance between segments ``a1 b1`` and ``a2 b2`` (``(…, 2)`` each): 0 where they
    cross, else the least of the four end-to-segment distances."""
    d = torch.stack([_point_segment(a1, a2, b2), _point_segment(b1, a2, b2),
                     _point_segment(a2, a1, b1), _point_segment(b2, a1, b1)]).amin(0)

    def side(p: torch.Tensor, q: torch.Tensor, r: torch.Tensor) -> torch.Tensor:
        return (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0])

    cross = (side(a1, b1, a2) * side(a1, b1, b2) < 0) & (side(a2, b2, a1) * side(a2, b2, b1) < 0)
    return torch.where(cross, torch.zeros_like(d), d)


@cached_tensors(maxsize=8)
def overlap_table(grid: int, suppress: int, device: str, max_length: float = 0.5) -> tuple[torch.Tensor, torch.Tensor]:
    """What a pick rules out, by bins and relative cell offsets: ``clash`` ``(BINS, BINS, (2g−1)²)``
    booleans — a proposal of bin j centred (dx, dy) cells from a pick of bin i overlaps it
    (chords closer than :data:`OVERLAP_DISTANCE`) or lies within ``suppress`` cells — and
    ``rel`` ``(g², g²)``, the offset index of cell b seen from cell a.

    Built once per process, at a painting's start: both chords are symmetric about their
    middles, so an offset clashes as its opposite does and only half of them are measured (in
    float32: 0.31 → 0.09 s, the same table)."""
    turn, length = _bin_table("cpu").unbind(-1)
    theta = turn * (2 * torch.pi)
    half = (length * max_length / 2)[:, None] * torch.stack([theta.cos(), theta.sin()], -1)  # (BINS, 2)
    w = 2 * grid - 1
    steps = torch.arange(-(grid - 1), grid)
    oy, ox = torch.meshgrid(steps, steps, indexing="ij")
    n = (w * w + 1) // 2  # offsets up to the middle (0, 0), in row-major order; the rest mirror them
    offset = (torch.stack([ox, oy], -1).float() / grid).view(w * w, 2)[:n]
    shape = (BINS, BINS, n, 2)
    a1, b1 = (-half).view(BINS, 1, 1, 2).expand(shape), half.view(BINS, 1, 1, 2).expand(shape)
    a2 = (offset.view(1, 1, n, 2) - half.view(1, BINS, 1, 2)).expand(shape)
    b2 = (offset.view(1, 1, n, 2) + half.view(1, BINS, 1, 2)).expand(shape)
    near = ((ox.abs() <= suppress) & (oy.abs() <= suppress)).view(w * w)[:n]
    measured = (segment_distance(a1, b1, a2, b2) < OVERLAP_DISTANCE) | near  # (BINS, BINS, n)
    clash = torch.cat([measured, measured[..., :-1].flip(-1)], -1)  # offset w² − 1 − i is offset i's opposite
    cy, cx = torch.meshgrid(torch.arange(grid), torch.arange(grid), indexing="ij")
    cy, cx = cy.flatten(), cx.flatten()
    rel = (cy[None, :] - cy[:, None] + grid - 1) * w + (cx[None, :] - cx[:, None] + grid - 1)
    return clash.contiguous().to(device), rel.to(device)


def proposal_actions(cells: torch.Tensor, bins: torch.Tensor, grid: int, max_length: float) -> torch.Tensor:
    """The 6-number actions ``(B, n, 6)`` of proposals: straight strokes centred on their cells
    (the part on the paper)."""
    centre = cell_centres(grid, str(cells.device))[cells]
    turn, length = bin_turn_length(bins)
    theta = turn * (2 * torch.pi)
    start, chord = chord_on_paper(centre, torch.cat([theta.cos(), theta.sin()], -1), length * (max_length / 2))
    flat = torch.full_like(turn, 0.5)
    return torch.cat([start, turn, chord / max_length, flat, flat], -1)


#: Samples per line integral of the longest stroke (its length spans this many steps).
LINE_SAMPLES = 16


@cached_tensors(maxsize=8)
def line_points(grid: int, max_length: float, device: str) -> torch.Tensor:
    """Sample points ``(g²·ANGLES·LINE_SAMPLES, 2)`` in [-1, 1] (grid_sample's units): for each cell
    and direction, points along the longest stroke centred there, nearest the centre first."""
    cy, cx = torch.meshgrid(torch.arange(grid), torch.arange(grid), indexing="ij")
    centre = (torch.stack([cx, cy], -1).reshape(-1, 1, 1, 2).double() + 0.5) / grid
    theta = torch.arange(ANGLES).double() * torch.pi / ANGLES
    direction = torch.stack([theta.cos(), theta.sin()], -1).view(1, ANGLES, 1, 2)
    j = torch.arange(LINE_SAMPLES)
    s = ((j // 2).double() + 0.5) * torch.where(j % 2 == 0, 1.0, -1.0) * (max_length / LINE_SAMPLES)
    pts = centre + s.view(1, 1, -1, 1) * direction
    return (pts * 2 - 1).float().reshape(-1, 2).to(device)


@cached_tensors(maxsize=8)
def line_mean_matrix(grid: int, max_length: float, size: int, device: str) -> torch.Tensor:
    """The means along every proposal's line as one sparse matrix ``(g²·BINS, size²)`` (CSR): row
    (cell, bin) holds the bilinear weights — exactly ``grid_sample``'s, zero outside the
    picture — of the nearest ``length_counts()`` samples of :func:`line_points` on a ``size``²
    feature map, over their count. One sparse product then reads all of them at once, twice as
    fast as sampling the points and averaging them (measured at batch 1 and 64)."""
    pix = (line_points(grid, max_length, "cpu").double() + 1) / 2 * size - 0.5  # pixel units, centres at k
    base = pix.floor()
    frac = pix - base
    cols, weights = [], []
    for dx, dy in ((0, 0), (1, 0), (0, 1), (1, 1)):
        x, y = base[:, 0] + dx, base[:, 1] + dy
        w = (frac[:, 0] if dx else 1 - frac[:, 0]) * (frac[:, 1] if dy else 1 - frac[:, 1])
        inside = (x >= 0) & (x < size) & (y >= 0) & (y < size)
        cols.append((y.clamp(0, size - 1) * size + x.clamp(0, size - 1)).long())
        weights.append(w * inside)
    cols = torch.stack(cols, -1).view(grid * grid * ANGLES, LINE_SAMPLES, 4)
    weights = torch.stack(weights, -1).view(grid * grid * ANGLES, LINE_SAMPLES, 4)
    rows, idx, vals = [], [], []
    for col, n in enumerate(length_counts()):
        row = torch.arange(grid * grid * ANGLES) * len(LENGTHS) + col  # bin = angle · nL + length
        rows.append(row[:, None, None].expand(-1, n, 4).reshape(-1))
        idx.append(cols[:, :n].reshape(-1))
        vals.append(weights[:, :n].reshape(-1) / n)
    rows, idx, vals = torch.cat(rows), torch.cat(idx), torch.cat(vals)
    keep = vals != 0
    m = torch.sparse_coo_tensor(torch.stack([rows[keep], idx[keep]]), vals[keep],
                                (grid * grid * BINS, size * size), check_invariants=True).coalesce()
    with warnings.catch_warnings():  # "CSR support is in beta": the product we use is tested here
        warnings.simplefilter("ignore", UserWarning)
        return m.float().to_sparse_csr().to(device)


@cached_tensors(maxsize=8)
def line_inside(grid: int, max_length: float, size: int, device: str) -> torch.Tensor:
    """``(g², BINS)``: the fraction of each proposal's line samples that lie on the picture (its
    :func:`line_mean_matrix` row applied to a picture of ones)."""
    ones = torch.ones(size * size, 1, device=device)
    return (line_mean_matrix(grid, max_length, size, device) @ ones).view(grid * grid, BINS)


def length_counts() -> list[int]:
    """How many of the nearest-first line samples each of :data:`LENGTHS` covers."""
    return [max(2, round(f * LINE_SAMPLES / 2) * 2) for f in LENGTHS]


#: Channels of the closed-form features: w·Σe², w·Σy², w·y (3), w, y (3), with w the content mask
#: (1 without one), e = canvas − target, y the target.
CLOSED_FORM = 9


def closed_form_features(x: torch.Tensor) -> torch.Tensor:
    """The per-pixel quantities a stroke's weighted L2 gain is made of, from an observation
    ``(B, 9[+1], s, s)`` → ``(B, CLOSED_FORM, s, s)``."""
    canvas, target = x[:, 0:3], x[:, 3:6]
    w = x[:, 9:10] if x.shape[1] > 9 else torch.ones_like(x[:, :1])
    return torch.cat([w * (canvas - target).pow(2).sum(1, keepdim=True), target_sums(target, w)], 1)


def target_sums(target: torch.Tensor, w: torch.Tensor) -> torch.Tensor:
    """The channels of :func:`closed_form_features` that depend on the target alone (all but the
    first): w·Σy², w·y (3), w, y (3)."""
    return torch.cat([w * target.pow(2).sum(1, keepdim=True), w * target, w, target], 1)


class CanvasFeatures:
    """A fine map's features of one batch of paintings, from their full resolution: the
    :func:`closed_form_features` sums a stroke's gain is made of, exact at the canvas's pixels,
    averaged down to the observation's size and blurred to the brush's width as a fine map's are.

    Features of the observation itself miss what varies within its pixels — late in a painting
    the texture a flat stroke cannot match — and rated such strokes too well (measured: 8
    faces/val, MSE at 200 strokes 0.00323 → 0.00291 for cm-l1; docs/TRAINING.md, session 7).
    Only the error channel changes as a painting goes on: the target's channels are computed
    once per painting. (Keeping their means along the global map's lines too measured slower:
    the sparse product's time is mostly its own, 0.18 ms for one channel against 0.29 for nine.)"""

    def __init__(self, target: torch.Tensor, weight: torch.Tensor | None, size: int) -> None:
        self.target, self.size = target, size
        self.weight = torch.ones_like(target[:, :1]) if weight is None else weight.to(target.dtype)
        w = self.weight
        self.band = _box_blur(size, str(target.device))
        self.static = self._blur(target_sums(target, w))
        self.phi: torch.Tensor | None = None
        self.error: torch.Tensor | None = None
        self.canvas: torch.Tensor | None = None
        #: the strokes the last exact round chose, with their coverage, to paint them by
        #: (:class:`~brushbot.agent.exact.ChosenStrokes`); None once the canvas changes
        self.chosen: ChosenStrokes | None = None
        #: the target's part of a map's closed-form gains, per line geometry (:meth:`ProposalMap.rate`)
        self.static_gains: dict[tuple, torch.Tensor] = {}
        #: whether the fine round scores its best-rated variants exactly on the canvas
        #: (:func:`~brushbot.agent.exact.straight_gains`); a paint-time setting the rollout sets
        self.exact = False
        #: strokes painted so far (the rollout sets it; a head may refine only a painting's first ones)
        self.done = 0

    def _blur(self, x: torch.Tensor) -> torch.Tensor:
        return self.band @ downsample(x, self.size) @ self.band.t()

    def update(self, canvas: torch.Tensor) -> torch.Tensor:
        """The features ``(B, CLOSED_FORM, size, size)`` for the canvases ``(B, 3, H, W)`` now."""
        e2 = (canvas - self.target).pow(2).sum(1, keepdim=True).mul_(self.weight)
        self.error = self._blur(e2)
        self.phi = torch.cat([self.error, self.static], 1)
        self.canvas = canvas
        self.chosen = None
        return self.phi


def closed_form_gain(m: torch.Tensor, inside: torch.Tensor | None = None) -> torch.Tensor:
    """Weighted L2 gain per pixel of a line's band of a hard stroke painted with the mean target
    colour c, mean(w·e²) − mean(w·(y − c)²), from line means ``(..., CLOSED_FORM)`` of
    :func:`closed_form_features`: Σ w(y − c)² = Σ w y² − 2c Σ w y + c² Σ w, c = mean(y).

    ``inside`` ``(...)`` is the fraction of the line's samples that lie on the picture (the means
    count the rest as zeros): the colour is then the mean over that part, and the gain per pixel
    of the whole line (the part off the picture gains nothing). Without it a stroke reaching past
    the border was rated as if painted in a colour darkened by the missing samples: the strokes
    along the border, the best ones late in a painting, were rated worst (docs/TRAINING.md,
    session 7)."""
    wy, w, y = m[..., 2:5], m[..., 5:6], m[..., 6:9]
    if inside is not None:
        y = y / inside.clamp_min(1e-3)[..., None]
    # written for few tensor operations: a painting's time goes to their count
    return (y * torch.addcmul(2 * wy, y, w, value=-1.0)).sum(-1) + (m[..., 0] - m[..., 1])


#: The first local round of a fine map: centre shifts (cells) and turns (fractions of a full
#: turn) tried around every pick, all combinations, each with every one of the local lengths (LOCAL_COUNTS).
LOCAL_SHIFTS = tuple((dx, dy) for dy in (-0.35, 0.0, 0.35) for dx in (-0.35, 0.0, 0.35))
LOCAL_TURNS = (-1 / 32, -1 / 64, 0.0, 1 / 64, 1 / 32)
#: The first round reads each (shift, turn) line once, :data:`NESTED_SAMPLES` samples nearest the
#: middle first (spaced as the longest stroke's :data:`LINE_SAMPLES`), and every length from the
#: same samples: the nearest 2, 4, …, 18 of them reach over a stroke whose chord is that much
#: less :data:`LOCAL_EXTEND` (for its round ends), the longest a little past the limit.
NESTED_SAMPLES = 18
LOCAL_COUNTS = (2, 4, 6, 8, 10, 12, 14, 16, 18)
LOCAL_LINES = len(LOCAL_SHIFTS) * len(LOCAL_TURNS)
LOCAL_VARIANTS = LOCAL_LINES * len(LOCAL_COUNTS)
#: The shortest chord a local round paints (a fraction of the limit): a dab.
MIN_CHORD = 0.02
#: How far (in brush widths) a local round's line reaches past the chord it rates: over the round
#: ends, of which the blur of the features already covers some. Measured (24 faces/val, neutral
#: head, MSE at 100 / 200 strokes): 0 → 0.00573 / 0.00295, ½ → 0.00532 / 0.00283 (no mask);
#: ¼, ¾ and 1 worse than ½ on 8 faces; lines of the global map reaching past did not help.
LOCAL_EXTEND = 0.5
#: A second, finer round around the first one's winner: shifts (cells), turns and length changes
#: (fractions of the limit), all relative to it. Measured: 0.0034 → 0.0032 (MSE at 200 strokes,
#: 16 faces/val, no learning); bends tried there as well gained 2 % more at 5× the variants.
FINE_SHIFTS = tuple((dx, dy) for dy in (-0.15, 0.0, 0.15) for dx in (-0.15, 0.0, 0.15))
FINE_TURNS = (-1 / 128, 0.0, 1 / 128)
FINE_LENGTHS = (-0.06, 0.0, 0.06)
#: With a painting's canvas at hand (paint time), the finer round's best-rated this many variants
#: of each pick are scored exactly (``agent/exact.py``) and the best kept: the closed form finds
#: good strokes, but misjudges nearby ones against each other. Measured (32 faces/val, cm-l1, exact
#: from stroke 50): MSE at 200 strokes 0.00284 → 0.00267; 27 of the 81 gained a little more
#: (16 faces: 0.00248 → 0.00242) at three times the cost.
EXACT_CANDIDATES = 9
#: Features of a fine map are box-blurred over this many pixels of the 64² observation: the
#: brush's width (0.05 of the canvas, 3.2 px there). Measured: no blur 0.0082, 3 px 0.0053
#: (MSE, 8 faces, no local round, round ends not counted).
FINE_BLUR = 3


@cached_tensors(maxsize=8)
def _box_blur(size: int, device: str) -> torch.Tensor:
    """``(size, size)``: ``B @ x @ Bᵀ`` is the mean over each pixel's :data:`FINE_BLUR`² box, as
    far as it lies in the picture (a separable average with the padding not counted)."""
    i = torch.arange(size)
    band = ((i[:, None] - i[None, :]).abs() <= FINE_BLUR // 2).double()
    return (band / band.sum(1, keepdim=True)).float().to(device)


def line_means(phi: torch.Tensor, centre: torch.Tensor, turn: torch.Tensor, length: torch.Tensor,
               samples: int = LINE_SAMPLES) -> torch.Tensor:
    """Means of features ``phi`` ``(B, C, s, s)`` along straight lines ``(B, n, …)`` given by their
    middle (canvas units), direction (fraction of a turn) and length (canvas units), ``samples``
    evenly spaced points each: ``(B, n, C)``."""
    chord = _direction(turn).mul_(length)  # (B, n, 2): the whole chord
    return _sample_lines(phi, centre, chord, _chord_steps(samples, str(phi.device))).mean(-1).transpose(1, 2)


def _direction(turn: torch.Tensor) -> torch.Tensor:
    """Unit vectors ``(…, 2)`` of directions ``(…, 1)`` given as fractions of a turn."""
    theta = turn * (2 * torch.pi)
    return torch.cat([theta.cos(), theta.sin()], -1)


def _sample_lines(phi: torch.Tensor, centre: torch.Tensor, step: torch.Tensor, along: torch.Tensor) -> torch.Tensor:
    """Bilinear samples ``(B, C, n, S)`` of ``phi`` at ``centre + along · step`` for lines ``(B, n, 2)``
    and sample positions ``along`` ``(1, 1, S, 1)`` in grid_sample's units (twice canvas units)."""
    b, n = centre.shape[:2]
    # in grid_sample's units (2 · canvas − 1), in one fused step: a painting's time goes to the count
    pts = torch.addcmul((centre * 2 - 1)[:, :, None], along, step[:, :, None])
    vals = F.grid_sample(phi, pts.view(b, n * along.shape[2], 1, 2), align_corners=False)
    return vals.view(b, phi.shape[1], n, along.shape[2])


@cached_tensors(maxsize=8)
def _chord_steps(samples: int, device: str) -> torch.Tensor:
    """``(1, 1, samples, 1)``: where a line's samples lie along its chord, in grid_sample's units
    (twice the fraction of the chord from its middle)."""
    frac = (torch.arange(samples, dtype=torch.float64) + 0.5) / samples - 0.5
    return (2 * frac).float().view(1, 1, -1, 1).to(device)


def stroke_area_units(length: torch.Tensor, brush_width: float, caps: bool) -> torch.Tensor:
    """Map units (learning/proposal_loss.GAIN_UNITS per pixel and channel, over 3 channels) of a
    per-pixel gain over the area of a stroke ``length`` long (canvas units): its band, and with
    ``caps`` its two round ends (a disc of the brush's width)."""
    area = length * brush_width + (torch.pi * (brush_width / 2) ** 2 if caps else 0.0)
    return area * 1000.0 / 3


def _variant_table(shifts: tuple[tuple[float, float], ...], turns: tuple[float, ...], lengths: tuple[float, ...],
                   grid: int) -> torch.Tensor:
    """Every combination of shifts (cells), turns and lengths as rows ``(n, 4)``: x, y shift in
    canvas units, turn, length."""
    shift = torch.tensor(shifts, dtype=torch.float64) / grid
    ns, nt, nl = len(shifts), len(turns), len(lengths)
    table = torch.cat([shift.view(ns, 1, 1, 2).expand(ns, nt, nl, 2),
                       torch.tensor(turns, dtype=torch.float64).view(1, nt, 1, 1).expand(ns, nt, nl, 1),
                       torch.tensor(lengths, dtype=torch.float64).view(1, 1, nl, 1).expand(ns, nt, nl, 1)], -1)
    return table.reshape(ns * nt * nl, 4).float()


@cached_tensors(maxsize=8)
def _local_variants(grid: int, device: str) -> tuple[torch.Tensor, torch.Tensor]:
    """The first round's lines as offsets ``(LOCAL_LINES, 3)`` (shift, turn) from the pick, the
    second round's variants as offsets ``(n, 4)`` (shift, turn, length) from the first's winner."""
    return (_variant_table(LOCAL_SHIFTS, LOCAL_TURNS, (0.0,), grid)[:, :3].contiguous().to(device),
            _variant_table(FINE_SHIFTS, FINE_TURNS, FINE_LENGTHS, grid).to(device))


@cached_tensors(maxsize=8)
def _nested_samples(max_length: float, device: str) -> tuple[torch.Tensor, torch.Tensor]:
    """Where the nearest-first samples of a line lie along it, ``(1, 1, NESTED_SAMPLES, 1)`` in
    grid_sample's units per unit of direction, and the matrix ``(NESTED_SAMPLES,
    len(LOCAL_COUNTS))`` whose column l averages the nearest ``LOCAL_COUNTS[l]`` of them."""
    j = torch.arange(NESTED_SAMPLES)
    s = ((j // 2).double() + 0.5) * torch.where(j % 2 == 0, 1.0, -1.0) * (max_length / LINE_SAMPLES)
    avg = torch.zeros(NESTED_SAMPLES, len(LOCAL_COUNTS), dtype=torch.float64)
    for col, n in enumerate(LOCAL_COUNTS):
        avg[:n, col] = 1.0 / n
    return (2 * s).float().view(1, 1, -1, 1).to(device), avg.float().to(device)


@cached_tensors(maxsize=8)
def local_lengths(max_length: float, brush_width: float, device: str,
                  extend: float) -> tuple[torch.Tensor, torch.Tensor]:
    """The chords (fractions of ``max_length``) ``(n,)`` the nearest :data:`LOCAL_COUNTS` samples
    rate — their reach less ``extend`` (canvas units) — and the map units of those strokes' areas
    ``(n,)``."""
    reach = torch.tensor(LOCAL_COUNTS, dtype=torch.float64) / LINE_SAMPLES
    lengths = (reach - extend / max_length).clamp(MIN_CHORD, 1.0).float()
    return lengths.to(device), stroke_area_units(lengths * max_length, brush_width, True).to(device)


def nested_line_means(phi: torch.Tensor, centre: torch.Tensor, turn: torch.Tensor, max_length: float) -> torch.Tensor:
    """Means of ``phi`` ``(B, C, s, s)`` along lines ``(B, n, …)`` (middle, direction) of every
    reach in :data:`LOCAL_COUNTS` (``m / LINE_SAMPLES`` of ``max_length``), from one set of samples
    per line: ``(B, n, len(LOCAL_COUNTS), C)``. The nearest ``m`` of the nearest-first samples are
    ``m`` evenly spaced ones along a line ``m / LINE_SAMPLES`` long (``m`` even), so each is
    :func:`line_means` of its length with ``m`` samples, at a fifth of the samples for all nine."""
    along, avg = (t.to(phi.dtype) for t in _nested_samples(max_length, str(phi.device)))
    return (_sample_lines(phi, centre, _direction(turn), along) @ avg).permute(0, 2, 3, 1)


class ProposalMap(nn.Module):
    """Observation → predicted gain of every proposal ``(B, BINS, g, g)``.

    The gain of an opaque stroke with its best colour is a function of a few sums along the
    stroke (of the error, of the target and its square, of the mask), so the map is built that
    way: per-pixel features at half the observation's resolution (a 6-px stroke's gain at 128²
    is a band's, and 4-px features measured best) — or, ``fine``, at its own resolution blurred
    to the brush's width — their means along each proposal's line, bilinear samples read by one
    sparse product for all cells, directions and lengths (:func:`line_mean_matrix`), and from
    those means:

    - a closed-form prior, the weighted L2 gain of a hard stroke with the mean colour
      (:func:`closed_form_gain`), times a learned scale per proposal — with no learning at all it
      paints 3.7 × the search planner's MSE at policy speed (``benchmarks/bench_proposal_ceiling.py``);
    - a learned correction (the reward's own loss, soft edges, borders): a small per-proposal
      network over the means of learned and closed-form features and their squares, zero at
      the start, so a new map begins at the prior.

    Without the prior, the learned map alone stayed far from exact in training (docs/TRAINING.md,
    session 5). A fine map also has :meth:`refine`, the local rounds around each pick.
    """

    def __init__(self, in_ch: int, grid: int, max_length: float, features: int = 8, hidden: int = 32,
                 brush_width: float = 0.05, fine: bool = False) -> None:
        super().__init__()
        self.grid, self.max_length, self.features, self.fine = grid, max_length, features, fine
        self.brush_width = brush_width
        #: how far the local rounds' lines reach past a stroke's chord, for its round ends
        self.local_extend = brush_width * LOCAL_EXTEND
        self.channels = features + CLOSED_FORM
        if features:  # features=0: the prior alone (what a map trained with no regression weight is)
            self.pixel = nn.Sequential(nn.Conv2d(in_ch, 16, 3, padding=1), nn.LeakyReLU(0.2, inplace=True),
                                       nn.Conv2d(16, features, 3, padding=1))
            self.mix = nn.Linear(2 * self.channels, hidden)
            self.bin_bias = nn.Parameter(torch.zeros(BINS, hidden))
            self.out = nn.Linear(hidden, 1)
            nn.init.zeros_(self.out.weight)
            nn.init.zeros_(self.out.bias)
        self.prior_scale = nn.Parameter(torch.ones(BINS))
        length = torch.tensor(LENGTHS).repeat(ANGLES)
        self.register_buffer("length", length, persistent=False)
        self.register_buffer("area_units", stroke_area_units(length * max_length, brush_width, fine),
                             persistent=False)

    def pixel_features(self, obs: torch.Tensor, painting: CanvasFeatures | None = None) -> torch.Tensor:
        """What the map reads along lines: ``(B, f + CLOSED_FORM, s', s')``, at half the
        observation's resolution, or (fine) at its own, blurred to the brush's width. A fine map
        given ``painting`` takes its closed-form features from there (the full resolution)."""
        x = obs.contiguous()  # per-pixel arithmetic on the actor's channels-last layout is ~3× slower
        if self.fine and painting is not None and painting.phi is not None:
            return torch.cat([self.pixel(x), painting.phi], 1) if self.features else painting.phi
        x = x if self.fine else F.avg_pool2d(x, 2)
        closed = closed_form_features(x)
        phi = torch.cat([self.pixel(x), closed], 1) if self.features else closed
        if self.fine:  # the box blur as two small matrix products: 4–6× faster than pooling
            band = _box_blur(phi.shape[-1], str(phi.device))  # (measured at batch 1 and 25)
            phi = band @ phi @ band.t()
        return phi.contiguous()

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.rate(self.pixel_features(obs))

    def rate(self, phi: torch.Tensor, painting: CanvasFeatures | None = None) -> torch.Tensor:
        """The gain map ``(B, BINS, g, g)`` from :meth:`pixel_features` (of ``painting``, if
        given: then only the error channel's line means are computed anew)."""
        b, c, size, _ = phi.shape
        g = self.grid
        lines = line_mean_matrix(g, self.max_length, size, str(phi.device))
        units = (self.area_units * self.prior_scale)[:, None]
        if painting is not None and phi is painting.phi and not self.features:
            return (self._painting_gain(painting, lines, size) * units).permute(2, 1, 0).reshape(b, BINS, g, g)
        # bin = angle · nL + length; the dense side contiguous (the product on a transposed view
        # measured 0.45 against 0.42 ms for 10 channels)
        means = (lines @ phi.reshape(b * c, size * size).t().contiguous()).view(g * g, BINS, b, c)
        inside = line_inside(g, self.max_length, size, str(phi.device))[..., None]  # (g², BINS, 1)
        gain = closed_form_gain(means[..., -CLOSED_FORM:], inside) * units
        if self.features:
            h = F.leaky_relu(self.mix(torch.cat([means, means * means], -1)) + self.bin_bias[:, None], 0.2)
            gain = gain + self.out(h)[..., 0] * self.length[:, None]  # (g², BINS, B)
        return gain.permute(2, 1, 0).reshape(b, BINS, g, g)

    def _painting_gain(self, painting: CanvasFeatures, lines: torch.Tensor, size: int) -> torch.Tensor:
        """:func:`closed_form_gain` per pixel of every line ``(g², BINS, B)`` for a painting's
        features. A gain is its error channel's line mean plus terms of the target alone, which
        a painting's lines keep from stroke to stroke: those are computed once, and each bundle
        reads one channel instead of nine (measured: 0.9 → 0.3 ms a bundle at 64², batch 1)."""
        b = painting.target.shape[0]
        key = (self.grid, self.max_length, size)
        static = painting.static_gains.get(key)
        if static is None:
            target = painting.static.reshape(b * (CLOSED_FORM - 1), size * size).t().contiguous()
            means = (lines @ target).view(-1, BINS, b, CLOSED_FORM - 1)
            inside = line_inside(self.grid, self.max_length, size, str(target.device))[..., None]
            static = painting.static_gains[key] = closed_form_gain(F.pad(means, (1, 0)), inside)
        error = painting.error.reshape(b, size * size)
        # one painting: a matrix-vector product, measured 0.13–0.2 against 0.23–0.33 ms
        error = torch.mv(lines, error[0]) if b == 1 else lines @ error.t().contiguous()
        return error.view(-1, BINS, b).add_(static)

    @torch.no_grad()
    def refine(self, phi: torch.Tensor, cells: torch.Tensor, bins: torch.Tensor,
               painting: CanvasFeatures | None = None) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """The local rounds: of every pick ``(B, k)`` and its :data:`LOCAL_VARIANTS` neighbours
        (shifted, turned, of every local length), the one the closed-form prior rates best, then
        the same around it on a finer scale; as its middle ``(B, k, 2)`` (canvas units),
        direction ``(B, k, 1)`` (fraction of a turn) and length ``(B, k, 1)`` (fraction of the
        limit). Not differentiable (the head's refinements of it are). With ``painting`` set to
        ``exact``, the finer round's :data:`EXACT_CANDIDATES` best-rated variants are scored
        exactly on its canvas and the best of those kept."""
        dev = str(phi.device)
        coarse, fine = _local_variants(self.grid, dev)
        # the closed-form features and a channel of ones, whose line means are the part on the picture
        phi = torch.cat([phi[:, -CLOSED_FORM:], torch.ones_like(phi[:, :1])], 1)
        pick = torch.cat([cell_centres(self.grid, dev)[cells], _bin_table(dev)[bins]], -1)  # (B, k, 4)
        best = self._best_nested(phi, pick, coarse)
        var, gain = self._rate_variants(phi, best, fine)
        if painting is not None and painting.exact and painting.canvas is not None:
            top = gain.topk(min(EXACT_CANDIDATES, gain.shape[-1]), -1).indices  # (B, k, m)
            cand = var.gather(2, top[..., None].expand(*top.shape, 4))
            best = self._best_exact(cand, painting)
        else:
            best = var.gather(2, gain.argmax(-1)[..., None, None].expand(*gain.shape[:2], 1, 4))[:, :, 0]
        mid, turn, length = best.split((2, 1, 1), -1)
        return mid, turn.remainder(1.0), length

    def _best_nested(self, phi: torch.Tensor, pick: torch.Tensor, lines: torch.Tensor) -> torch.Tensor:
        """The first round: of every pick's :data:`LOCAL_LINES` shifted, turned lines and each of
        :func:`local_lengths` along them (one set of samples per line), the best rated per pick
        ``(B, k, 4)``: middle, turn, length fraction. ``phi``: the closed-form features and a
        channel of ones."""
        b, k, _ = pick.shape
        var = pick[:, :, None, :3] + lines  # (B, k, n, 3): middle, turn
        means = nested_line_means(phi, var[..., :2].reshape(b, -1, 2), var[..., 2:].reshape(b, -1, 1),
                                  self.max_length)
        lengths, units = local_lengths(self.max_length, self.brush_width, str(phi.device), self.local_extend)
        gain = closed_form_gain(means[..., :-1], means[..., -1]) * units  # (B, k·n, lengths)
        best = gain.view(b, k, -1).argmax(-1)  # (B, k) over line · lengths
        line, length = best // len(LOCAL_COUNTS), best % len(LOCAL_COUNTS)
        won = var.gather(2, line[..., None, None].expand(b, k, 1, 3))[:, :, 0]
        return torch.cat([won, lengths[length][..., None]], -1)

    def _rate_variants(self, phi: torch.Tensor, base: torch.Tensor, table: torch.Tensor
                       ) -> tuple[torch.Tensor, torch.Tensor]:
        """``base + table`` (strokes ``(B, k, 4)``: middle, turn, length fraction), as strokes
        ``(B, k, n, 4)``, and their closed-form ratings ``(B, k, n)``."""
        b, k, _ = base.shape
        n = table.shape[0]
        var = (base[:, :, None] + table).view(b, k * n, 4)
        var[..., 3].clamp_(MIN_CHORD, 1.0)
        chord = var[..., 3:] * self.max_length
        means = line_means(phi, var[..., :2], var[..., 2:3], chord + self.local_extend)  # over the round ends too
        gain = closed_form_gain(means[..., :-1], means[..., -1]) * stroke_area_units(chord[..., 0], self.brush_width,
                                                                                    self.fine)
        return var.view(b, k, n, 4), gain.view(b, k, n)

    def _best_exact(self, cand: torch.Tensor, painting: CanvasFeatures) -> torch.Tensor:
        """Of candidate strokes ``(B, k, m, 4)`` (middle, turn, length fraction) the best per pick
        ``(B, k, 4)`` by their exact gain on ``painting``'s canvas, painted as the actor paints them
        (the part of the chord on the paper)."""
        b, k, m, _ = cand.shape
        size = painting.target.shape[-1]
        unit = _direction(cand[..., 2:3])
        start, chord = chord_on_paper(cand[..., :2].clamp(0.0, 1.0), unit, cand[..., 3:] * (self.max_length / 2))
        end = torch.addcmul(start, chord, unit)
        gain, scored = straight_gains(painting.canvas, painting.target, painting.weight, start * size, end * size,
                                      self.brush_width / 2 * size, keep=True)
        choice = gain.argmax(-1)  # (B, k)
        won = torch.cat([start, end, cand[..., 2:3].remainder(1.0), chord], -1)
        won = won.gather(2, choice[..., None, None].expand(b, k, 1, 6))[:, :, 0]
        painting.chosen = ChosenStrokes(*won.split((2, 2, 1, 1), -1), *scored.chosen(choice))
        return cand.gather(2, choice[..., None, None].expand(b, k, 1, 4))[:, :, 0]

    def learns(self) -> bool:
        """Whether the learned correction can be non-zero (it starts at exactly zero)."""
        return bool(self.features) and bool(self.out.weight.any() or self.out.bias.any())
