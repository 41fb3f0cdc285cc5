"""The data model: a painting is a canvas, a brush, a palette and strokes in paint order."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from brushbot.core.brush import Brush, Canvas
from brushbot.core.geometry import arc_length, shorten


@dataclass(frozen=True)
class PaletteColor:
    """One paint: its colour and how much of the picture it covers (how much paint to mix)."""

    rgb: tuple[float, float, float]
    share: float = 0.0
    lab: tuple[float, float, float] | None = None

    @property
    def hex(self) -> str:
        return rgb_to_hex(self.rgb)


def rgb_to_hex(rgb: tuple[float, float, float] | np.ndarray) -> str:
    r, g, b = (int(round(float(np.clip(c, 0.0, 1.0)) * 255)) for c in rgb)
    return f"#{r:02x}{g:02x}{b:02x}"


def hex_to_rgb(text: str) -> tuple[float, float, float]:
    s = text.lstrip("#")
    if len(s) != 6:
        raise ValueError(f"not a #rrggbb colour: {text!r}")
    return tuple(int(s[i : i + 2], 16) / 255.0 for i in (0, 2, 4))  # type: ignore[return-value]


@dataclass(frozen=True)
class Stroke:
    """One brush stroke: a quadratic Bézier in canvas units and its paint."""

    id: int
    ctrl: np.ndarray  # (3, 2) P0, P1, P2
    rgb: np.ndarray  # (3,) in [0, 1]
    color: int  # palette index, -1 when the painting has no palette
    width: float  # brush width, canvas units


@dataclass
class Painting:
    """Strokes in paint order, stored as arrays so a whole plan is processed in one call."""

    canvas: Canvas
    brush: Brush
    ctrl: np.ndarray  # (N, 3, 2) float64, canvas units
    rgb: np.ndarray  # (N, 3) float64 in [0, 1]
    color: np.ndarray  # (N,) int64 palette index or -1
    ids: np.ndarray  # (N,) int64 stable ids
    palette: list[PaletteColor] = field(default_factory=list)
    meta: dict[str, Any] = field(default_factory=dict)
    widths: np.ndarray | None = None  # (N,) brush width per stroke, canvas units

    def __post_init__(self) -> None:
        # Tiles paint with a finer brush; strokes without their own width use the painting's.
        if self.widths is None:
            self.widths = np.full(len(self.ctrl), self.brush.width, dtype=np.float64)
        else:
            self.widths = np.asarray(self.widths, dtype=np.float64).reshape(len(self.ctrl))

    @classmethod
    def from_arrays(
        cls,
        canvas: Canvas,
        brush: Brush,
        ctrl: np.ndarray,
        rgb: np.ndarray,
        *,
        color: np.ndarray | None = None,
        palette: list[PaletteColor] | None = None,
        meta: dict[str, Any] | None = None,
        widths: np.ndarray | None = None,
    ) -> Painting:
        """Build a painting, enforcing the brush's length limit by shortening over-long curves."""
        ctrl = np.asarray(ctrl, dtype=np.float64).reshape(-1, 3, 2)
        n = len(ctrl)
        rgb = np.clip(np.asarray(rgb, dtype=np.float64).reshape(n, 3), 0.0, 1.0)
        col = np.full(n, -1, dtype=np.int64) if color is None else np.asarray(color, np.int64)
        return cls(
            canvas=canvas,
            brush=brush,
            ctrl=shorten(ctrl, brush.max_length) if n else ctrl,
            rgb=rgb,
            color=col,
            ids=np.arange(n, dtype=np.int64),
            palette=list(palette or []),
            meta=dict(meta or {}),
            widths=widths,
        )

    def __len__(self) -> int:
        return len(self.ctrl)

    def __iter__(self) -> Iterator[Stroke]:
        for i in range(len(self)):
            yield Stroke(int(self.ids[i]), self.ctrl[i], self.rgb[i], int(self.color[i]), float(self.widths[i]))

    def head(self, n: int) -> Painting:
        """The first ``n`` strokes (the painting as it looks after ``n`` strokes)."""
        return Painting(
            self.canvas, self.brush, self.ctrl[:n], self.rgb[:n], self.color[:n], self.ids[:n],
            self.palette, self.meta, self.widths[:n],
        )

    def tail(self, first: int) -> Painting:
        """The strokes from ``first`` on (what is left to paint after the first ``first``)."""
        return Painting(
            self.canvas, self.brush, self.ctrl[first:], self.rgb[first:], self.color[first:], self.ids[first:],
            self.palette, self.meta, self.widths[first:],
        )

    def lengths(self) -> np.ndarray:
        return arc_length(self.ctrl) if len(self) else np.zeros(0)

    def with_palette(self, palette: list[PaletteColor], index: np.ndarray) -> Painting:
        """Re-colour every stroke with its palette paint."""
        colors = np.array([p.rgb for p in palette], dtype=np.float64)
        index = np.asarray(index, dtype=np.int64)
        return Painting(
            self.canvas, self.brush, self.ctrl, colors[index] if len(index) else self.rgb[:0],
            index, self.ids, list(palette), self.meta, self.widths,
        )
