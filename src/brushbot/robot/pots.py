"""Pots over the whole job: every paint is mixed once, in the amount the whole job uses.

With more paints than pots a pot must change hands. The paint leaving it is either not needed
again (empty and rinse the pot) or needed later (set the pot aside, covered, and put it back when
its paint comes round again): so no paint is ever emptied and then asked for again, and no prompt
asks to mix a paint twice. The pot to free is the one whose paint is needed again latest (Belady),
which keeps swaps to the fewest.
"""

from __future__ import annotations

from dataclasses import dataclass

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
    """What happens to the pots when colour run ``run`` starts."""

    run: int
    color: int
    pot: int
    action: str  # "" (already in its pot) | mix | restore
    previous: int = -1  # the colour the pot held, -1 if it was empty
    keep: bool = False  # that colour is needed again: set the pot aside instead of emptying it


def assign(sequence: list[int], n_pots: int, held: tuple[int, ...] = (),
           mixed_before: tuple[int, ...] = ()) -> list[PotEvent]:
    """One event per colour run of ``sequence`` (the colour of each run, in painting order).

    ``held``: the colour in each pot when the sequence starts (-1 empty; a job continued after a
    replan), ``mixed_before``: every colour mixed before it (in a pot or set aside), so none of
    them is asked for again."""
    pots: list[int | None] = [c if c >= 0 else None for c in held] + [None] * (n_pots - len(held))
    mixed: set[int] = set(mixed_before) | {c for c in held if c >= 0}
    out = []
    for i, col in enumerate(sequence):
        if col in pots:
            out.append(PotEvent(i, col, pots.index(col), ""))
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
