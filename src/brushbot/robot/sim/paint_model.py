"""Paint as a real brush lays it, for the simulator: width from press depth, thinning as the load
runs down, skipping when nearly dry.

The host knows none of this; ``brushbot robot stroke-test`` measures it from a photographed test
sheet. Without a paint model the simulated brush is an opaque capsule of constant width.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PaintModel:
    """A round brush with acrylic: the simulator's ground truth."""

    tip_mm: float = 2.0  #: width of the mark the bristles' tips leave at first touch
    spread_mm: float = 10.0  #: width the bristles add when pressed right down
    press_scale_mm: float = 1.2  #: press depth over which the spread builds (1 − e^(−d/scale))
    thin: float = 0.25  #: share of the width lost as the load runs from full to empty
    skip_below: float = 0.3  #: load fraction under which the mark starts to skip
    seed: int = 0

    def width_mm(self, press_mm: np.ndarray, load: np.ndarray | float = 1.0) -> np.ndarray:
        """Mark width at this press depth (mm below first touch) and load fraction (0–1)."""
        d = np.maximum(np.asarray(press_mm, dtype=np.float64), 0.0)
        full = self.tip_mm + self.spread_mm * (1.0 - np.exp(-d / self.press_scale_mm))
        return full * (1.0 - self.thin * (1.0 - np.clip(load, 0.0, 1.0)))

    def coverage(self, load: np.ndarray | float) -> np.ndarray:
        """Share of the mark that takes paint: 1 down to ``skip_below`` of the load, then falling to 0."""
        return np.clip(np.asarray(load, dtype=np.float64) / self.skip_below, 0.0, 1.0)

    def grain(self, shape: tuple[int, int]) -> np.ndarray:
        """The paper's tooth: a fixed random field in [0, 1) where a dry brush skips first."""
        return np.random.default_rng(self.seed).random(shape)
