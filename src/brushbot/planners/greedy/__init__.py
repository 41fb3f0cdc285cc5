"""The greedy planner, the default painter: a closed-form gain map of stroke proposals
(``proposals/``), refined by local rounds and placed by ``refined.py``, then an exact round on the
canvas (``exact.py``); ``painter.py`` paints bundles with it, ``planner.py`` is the planner.
Nothing in it is learned. The learned shortlist policies (``agent/``) rank its proposals."""
