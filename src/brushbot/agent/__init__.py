"""The painter at paint time: what a policy file holds, what its actor observes, where its strokes
go (``placement/``: one strategy per file; ``proposals/``: the closed-form gain map the refined
strategy picks from) and how it paints a batch bundle by bundle (``rollout.py``). The planners
paint with it; the trainer (``learning``) builds on it."""
