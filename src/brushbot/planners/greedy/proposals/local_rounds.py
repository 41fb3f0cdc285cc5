"""The local rounds: each pick of a bundle moved, turned and resized to the best nearby stroke.

A map's pick is a stroke centred on a grid cell in one of a few directions and lengths. Two
rounds then rate nearby strokes of every pick — :data:`LOCAL_VARIANTS` shifted, turned, of any of
:func:`local_lengths`, then finer ones around the best — the same closed-form way, and keep the
best. At paint time the finer round hands its :data:`EXACT_CANDIDATES` best-rated variants to the
exact scorer (``planners/greedy/exact.py``: the renderer's coverage on the full-size canvas): the closed
form finds the right neighbourhood but misjudges its members against each other (16 faces/val,
cm-l1, MSE at 200 strokes 0.00261 → 0.00243).
"""

from __future__ import annotations

import torch

from brushbot.planners.actions import chord_on_paper
from brushbot.planners.greedy.exact import ChosenStrokes, Scored, straight_gains
from brushbot.planners.greedy.proposals.closed_form import closed_form_gain, stroke_area_units
from brushbot.planners.greedy.proposals.lines import LINE_SAMPLES, line_means, sample_lines, unit_vectors
from brushbot.planners.greedy.proposals.painting import CanvasView
from brushbot.render.cache import cached_tensors

#: The first local round: centre shifts (cells) and turns (fractions of a full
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
#: of each pick are scored exactly (``planners/greedy/exact.py``) and the best kept: the closed form finds
#: good strokes, but misjudges nearby ones against each other. Measured (32 faces/val, cm-l1, exact
#: from stroke 50): MSE at 200 strokes 0.00284 → 0.00267; 27 of the 81 gained a little more
#: (16 faces: 0.00248 → 0.00242) at three times the cost.
EXACT_CANDIDATES = 9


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
def local_variants(grid: int, device: str) -> tuple[torch.Tensor, torch.Tensor]:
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
    return lengths.to(device), stroke_area_units(lengths * max_length, brush_width).to(device)


def nested_line_means(phi: torch.Tensor, centre: torch.Tensor, turn: torch.Tensor, max_length: float) -> torch.Tensor:
    """Means of ``phi`` ``(B, C, s, s)`` along lines ``(B, n, …)`` (middle, direction) of every
    reach in :data:`LOCAL_COUNTS` (``m / LINE_SAMPLES`` of ``max_length``), from one set of samples
    per line: ``(B, n, len(LOCAL_COUNTS), C)``. The nearest ``m`` of the nearest-first samples are
    ``m`` evenly spaced ones along a line ``m / LINE_SAMPLES`` long (``m`` even), so each is
    :func:`line_means` of its length with ``m`` samples, at a fifth of the samples for all nine."""
    along, avg = (t.to(phi.dtype) for t in _nested_samples(max_length, str(phi.device)))
    return (sample_lines(phi, centre, unit_vectors(turn), along) @ avg).permute(0, 2, 3, 1)



def best_nested(phi: torch.Tensor, pick: torch.Tensor, lines: torch.Tensor, max_length: float,
                brush_width: float) -> torch.Tensor:
    """The first round: of every pick's :data:`LOCAL_LINES` shifted, turned lines and each of
    :func:`local_lengths` along them (one set of samples per line), the best rated per pick
    ``(B, k, 4)``: middle, turn, length fraction. ``phi``: the closed-form features and a
    channel of ones."""
    b, k, _ = pick.shape
    var = pick[:, :, None, :3] + lines  # (B, k, n, 3): middle, turn
    means = nested_line_means(phi, var[..., :2].reshape(b, -1, 2), var[..., 2:].reshape(b, -1, 1), max_length)
    lengths, units = local_lengths(max_length, brush_width, str(phi.device), brush_width * LOCAL_EXTEND)
    gain = closed_form_gain(means[..., :-1], means[..., -1]) * units  # (B, k·n, lengths)
    best = gain.view(b, k, -1).argmax(-1)  # (B, k) over line · lengths
    line, length = best // len(LOCAL_COUNTS), best % len(LOCAL_COUNTS)
    won = var.gather(2, line[..., None, None].expand(b, k, 1, 3))[:, :, 0]
    return torch.cat([won, lengths[length][..., None]], -1)


def rate_variants(phi: torch.Tensor, base: torch.Tensor, table: torch.Tensor, max_length: float,
                  brush_width: float) -> tuple[torch.Tensor, torch.Tensor]:
    """``base + table`` (strokes ``(B, k, 4)``: middle, turn, length fraction), as strokes
    ``(B, k, n, 4)``, and their closed-form ratings ``(B, k, n)``."""
    b, k, _ = base.shape
    n = table.shape[0]
    var = (base[:, :, None] + table).view(b, k * n, 4)
    var[..., 3].clamp_(MIN_CHORD, 1.0)
    chord = var[..., 3:] * max_length
    means = line_means(phi, var[..., :2], var[..., 2:3], chord + brush_width * LOCAL_EXTEND)  # over the round ends
    gain = closed_form_gain(means[..., :-1], means[..., -1]) * stroke_area_units(chord[..., 0], brush_width)
    return var.view(b, k, n, 4), gain.view(b, k, n)


def top_variants(var: torch.Tensor, gain: torch.Tensor, count: int) -> torch.Tensor:
    """The ``count`` best-rated of each pick's variants ``(B, k, n, 4)`` by their closed-form
    ``gain`` ``(B, k, n)``: ``(B, k, m, 4)``."""
    top = gain.topk(min(count, gain.shape[-1]), -1).indices
    return var.gather(2, top[..., None].expand(*top.shape, 4))


def exact_variant_gains(cand: torch.Tensor, view: CanvasView, max_length: float, brush_width: float,
                        keep: bool = True
                        ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor, Scored | None]:
    """Exact gains ``(B, k, m)`` on ``view``'s canvas of candidate strokes ``(B, k, m, 4)`` (middle,
    turn, length fraction), painted as the actor paints them (the part of the chord on the paper),
    with those strokes' start and end ``(B, k, m, 2)`` and chord ``(B, k, m, 1)``, and, with
    ``keep``, what scoring found (:class:`~brushbot.planners.greedy.exact.Scored`) to paint one of them with."""
    features = view.features
    size = features.target.shape[-1]
    unit = unit_vectors(cand[..., 2:3])
    start, chord = chord_on_paper(cand[..., :2].clamp(0.0, 1.0), unit, cand[..., 3:] * (max_length / 2))
    end = torch.addcmul(start, chord, unit)
    found = straight_gains(view.canvas, features.target, features.weight, start * size, end * size,
                           brush_width / 2 * size, loss=features.score_loss, keep=keep, palette=features.palette)
    gain, scored = found if keep else (found, None)
    return gain, start, end, chord, scored


def best_exact(cand: torch.Tensor, view: CanvasView, max_length: float,
               brush_width: float) -> tuple[torch.Tensor, ChosenStrokes]:
    """Of candidate strokes ``(B, k, m, 4)`` (middle, turn, length fraction) the best per pick
    ``(B, k, 4)`` by their exact gain on ``view``'s canvas (:func:`exact_variant_gains`), and the
    chosen strokes with the coverage they were scored by (to paint them with)."""
    b, k, m, _ = cand.shape
    gain, start, end, chord, scored = exact_variant_gains(cand, view, max_length, brush_width)
    choice = gain.argmax(-1)  # (B, k)
    won = torch.cat([start, end, cand[..., 2:3].remainder(1.0), chord], -1)
    won = won.gather(2, choice[..., None, None].expand(b, k, 1, 6))[:, :, 0]
    chosen = ChosenStrokes(*won.split((2, 2, 1, 1), -1), *scored.chosen(choice))
    return cand.gather(2, choice[..., None, None].expand(b, k, 1, 4))[:, :, 0], chosen
