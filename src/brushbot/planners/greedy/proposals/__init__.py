"""Stroke proposals: a dense map of closed-form gains over a discrete set of straight strokes.

- ``bins.py``: the strokes rated at every cell (directions × lengths);
- ``closed_form.py``: a stroke's weighted L2 gain from means of nine per-pixel sums;
- ``lines.py``: those means along lines, for the whole map at once or for a few strokes;
- ``painting.py``: the sums at a painting's full resolution (paint time);
- ``gain_map.py``: the map itself, and the local rounds' entry point;
- ``local_rounds.py``: each pick moved, turned and resized to its best nearby stroke, the last
  round scored exactly at paint time;
- ``selection.py``: a bundle's picks from the map, never two that overlap.

With no learning at all (a neutral head) this is the greedy planner (``planners/greedy/planner.py``);
its measured quality and time against the search planner are in docs/RESULTS.md.
"""
