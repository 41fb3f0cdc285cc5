"""Pots over the whole job: every paint is mixed once, in the amount the whole job uses.

With more paints than pots a pot must change hands. The paint leaving it is either not needed
again (empty and rinse the pot) or needed later (set the pot aside, covered, and put it back when
its paint comes round again): so no paint is ever emptied and then asked for again, and no prompt
asks to mix a paint twice. The pot to free is the one whose paint is needed again latest
(Belady: the fewest actions for a given order). The arm stops for the person only when a paint
it needs is not on the table, and each action is asked at the earliest stop where it can be done
(the pot it frees is not dipped into again before the action was due), so several pots are seen
to at one stop and the stops are as few as these actions allow.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from brushbot.robot.brushes import dip_ml

#: Paint a pot needs (ml): the painted area under a wet film this thick, what each dip leaves on
#: the brush and the rim (:func:`brushbot.robot.brushes.dip_ml`), a margin, and at least enough to
#: cover the brush's dip depth.
FILM_MM = 0.1
MARGIN = 1.3
MIN_ML = 3.0


@dataclass(frozen=True)
class PotEvent:
    """One pot action, asked at the stop before colour run ``run``."""

    run: int
    color: int
    pot: int
    action: str  # mix | restore
    previous: int = -1  # the colour the pot held, -1 if it was empty
    keep: bool = False  # that colour is needed again: set the pot aside instead of emptying it


def belady(sequence: list[int], n_pots: int, held: tuple[int, ...] = (),
           mixed_before: tuple[int, ...] = ()) -> list[PotEvent]:
    """One action per colour run whose paint is not on the table, at that run: the pot given up is
    the one whose paint is needed again latest (fewest actions for this order).

    ``held``: the colour in each pot when the sequence starts (-1 empty; a job continued after a
    replan), ``mixed_before``: every colour mixed before it (in a pot or set aside), so none of
    them is asked for again."""
    pots: list[int | None] = [c if c >= 0 else None for c in held] + [None] * (n_pots - len(held))
    mixed: set[int] = set(mixed_before) | {c for c in held if c >= 0}
    out = []
    for i, col in enumerate(sequence):
        if col in pots:
            continue
        rest = sequence[i + 1 :]
        if None in pots:
            k = pots.index(None)
        else:
            k = max(range(n_pots), key=lambda p: rest.index(pots[p]) if pots[p] in rest else len(rest))
        prev = pots[k]
        out.append(PotEvent(i, col, k, "restore" if col in mixed else "mix",
                            -1 if prev is None else prev, prev is not None and prev in rest))
        mixed.add(col)
        pots[k] = col
    return out


def assign(sequence: list[int], n_pots: int, per_stop: int | None = None, stopped: frozenset[int] = frozenset(),
           held: tuple[int, ...] = (), mixed_before: tuple[int, ...] = ()) -> list[PotEvent]:
    """The pot actions of a job whose colour runs are ``sequence`` (the colour of each run, in
    painting order), in the order they are asked: :func:`belady`'s, each moved to the stop before
    it where it can be done (the paint it gives up is not used from there to the action's own
    run), at most ``per_stop`` a stop (None: no limit). ``stopped``: runs before which the arm
    stops anyway (a brush change). With no limit, the fewest stops these actions allow.
    ``held``, ``mixed_before``: the table a continued job starts from (:func:`belady`)."""
    out: list[PotEvent] = []
    stop, at_stop = 0, 0
    last: dict[int, int] = {}  # colour → its latest run so far
    events = iter(belady(sequence, n_pots, held, mixed_before))
    e = next(events, None)
    for i, col in enumerate(sequence):
        if i in stopped:
            stop, at_stop = i, 0
        while e is not None and e.run == i:
            free_from = 0 if e.previous < 0 else last.get(e.previous, -1) + 1
            if free_from <= stop and (per_stop is None or at_stop < per_stop):
                e, at_stop = replace(e, run=stop), at_stop + 1
            else:
                stop, at_stop = i, 1
            out.append(e)
            e = next(events, None)
        last[col] = i
    return out


def pot_of_runs(sequence: list[int], events: list[PotEvent], held: tuple[int, ...] = ()) -> list[int]:
    """The pot each colour run dips into, once the actions asked before it are done (``held``: the
    colour in each pot to begin with, -1 empty)."""
    where: dict[int, int] = {c: k for k, c in enumerate(held) if c >= 0}
    at = iter(events)
    e = next(at, None)
    out = []
    for i, col in enumerate(sequence):
        while e is not None and e.run == i:
            where[e.color] = e.pot
            e = next(at, None)
        out.append(where[col])
    return out


def stops(events: list[PotEvent]) -> int:
    """How often the arm stops for the person to see to the pots."""
    return len({e.run for e in events})


def paint_ml(area_mm2: float, dips_ml: float) -> float:
    """Millilitres to mix for an area painted and the paint lost to dips (rounded up)."""
    ml = (area_mm2 * FILM_MM / 1000.0 + dips_ml) * MARGIN
    return float(np.ceil(max(MIN_ML, ml)))


def job_ml(strokes: list[tuple[int, float, float]], dips: list[tuple[int, float]]) -> dict[int, float]:
    """Paint per colour for the whole job from the strokes it paints (colour, length mm, brush
    width mm) and its dips (colour, brush width mm): the area each brush really covers."""
    area: dict[int, float] = {}
    lost: dict[int, float] = {}
    for c, length, width in strokes:
        area[c] = area.get(c, 0.0) + length * width
    for c, width in dips:
        lost[c] = lost.get(c, 0.0) + dip_ml(width)
    return {c: paint_ml(area.get(c, 0.0), lost.get(c, 0.0)) for c in sorted(set(area) | set(lost))}


def recipes(hex_colors: list[str]) -> list[str]:
    """A mixing recipe from base tubes for each paint (`brushbot palette` gives the same)."""
    from brushbot.core.mixing import mixing_hints
    from brushbot.core.painting import hex_to_rgb

    if not hex_colors:
        return []
    return [str(r) for r in mixing_hints(np.array([hex_to_rgb(h) for h in hex_colors]))]
