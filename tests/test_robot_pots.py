"""Pots over the whole job: the fewest pot actions for the order, asked at the fewest stops, and no
paint emptied while the job still needs it."""

from __future__ import annotations

import numpy as np

from brushbot.robot import pots


def replay(sequence: list[int], events: list[pots.PotEvent], n_pots: int) -> set[int]:
    """Do the actions as asked; every run must find its paint in a pot, no paint may be mixed twice
    or come back after it was emptied. Returns the stops (runs where the person is asked)."""
    held: list[int | None] = [None] * n_pots
    mixed, emptied = set(), set()
    at = iter(events)
    e = next(at, None)
    for i, col in enumerate(sequence):
        while e is not None and e.run == i:
            assert e.color not in emptied, f"paint {e.color} asked for after its pot was emptied"
            assert (e.action == "mix") == (e.color not in mixed)
            assert held[e.pot] == (None if e.previous < 0 else e.previous)
            if e.previous >= 0 and not e.keep:
                assert e.previous not in sequence[i:]  # emptied only when no longer needed
                emptied.add(e.previous)
            held[e.pot] = e.color
            mixed.add(e.color)
            e = next(at, None)
        assert col in held, f"run {i} needs paint {col}, not in a pot"
    assert e is None
    return {ev.run for ev in events}


def fewest_actions(sequence: list[int], n_pots: int) -> int:
    """By trying every choice of pot to give up (small cases only)."""
    states = {frozenset(): 0}
    for col in sequence:
        nxt: dict[frozenset[int], int] = {}
        for held, cost in states.items():
            if col in held:
                options = [held]
            elif len(held) < n_pots:
                options = [held | {col}]
            else:
                options = [(held - {c}) | {col} for c in held]
            for o in options:
                extra = 0 if col in held else 1
                nxt[o] = min(nxt.get(o, 10**9), cost + extra)
        states = nxt
    return min(states.values())


def test_belady_needs_the_fewest_pot_actions() -> None:
    rng = np.random.default_rng(5)
    for _ in range(40):
        seq = [int(c) for c in rng.integers(0, 5, 12)]
        assert len(pots.belady(seq, 3)) == fewest_actions(seq, 3)


def test_actions_are_belady_and_asked_together_where_they_can_be() -> None:
    rng = np.random.default_rng(3)
    for _ in range(50):
        n_pots, seq = 3, [int(c) for c in rng.integers(0, 6, 40)]
        seq = [c for k, c in enumerate(seq) if k == 0 or c != seq[k - 1]]
        one, grouped = pots.assign(seq, n_pots, per_stop=1), pots.assign(seq, n_pots)
        assert len(one) == len(grouped) == len(pots.belady(seq, n_pots))  # the fewest actions
        replay(seq, one, n_pots)
        stops = replay(seq, grouped, n_pots)
        assert len(stops) <= len({e.run for e in one})
    # paint 4 takes pot 0, whose paint is dipped into at run 5: it cannot be asked at run 4's stop
    events = pots.assign([0, 1, 2, 0, 3, 0, 4, 3, 1], 3)
    assert [(e.run, e.color, e.pot) for e in events if e.previous >= 0] == [(4, 3, 2), (6, 4, 0)]
    # paint 4 takes pot 1 (paint 1, needed last, not used since run 1): asked with paint 3 at run 4
    events = pots.assign([0, 1, 2, 0, 3, 4, 0, 3, 1], 3)
    later = [(e.run, e.color, e.pot, e.keep) for e in events if e.previous >= 0]
    assert later[:2] == [(4, 3, 2, False), (4, 4, 1, True)] and pots.stops(events) == 3


def test_a_paint_emptied_is_never_asked_for_again() -> None:
    seq = [0, 1, 2, 3, 0, 2, 1, 3, 0]
    events = pots.assign(seq, 3)
    replay(seq, events, 3)
    assert any(e.keep for e in events)  # a pot set aside, not emptied, when its paint comes back
