"""The physical constraints of a real brush and canvas (the paper's defaults)."""

from __future__ import annotations

from dataclasses import dataclass

#: The paper's robot paper: 20 cm wide.
DEFAULT_WIDTH_MM = 200.0


@dataclass(frozen=True)
class Brush:
    """A fixed-width, opaque brush. Sizes are fractions of the canvas width.

    The paper constrains the brush to 5 % of the canvas width and strokes to at most half the
    canvas width, painted opaquely on a white canvas.
    """

    width: float = 0.05
    max_length: float = 0.5

    def __post_init__(self) -> None:
        if not 0.0 < self.width <= 1.0:
            raise ValueError(f"brush width must be in (0, 1] of the canvas width, got {self.width}")
        if not 0.0 < self.max_length <= 2.0:
            raise ValueError(f"max stroke length must be in (0, 2] canvas widths, got {self.max_length}")

    @property
    def radius(self) -> float:
        return self.width / 2.0

    def scaled(self, factor: float) -> Brush:
        """The same physical brush seen on a canvas ``factor`` times narrower (a tile)."""
        return Brush(width=self.width * factor, max_length=self.max_length * factor)


@dataclass(frozen=True)
class Canvas:
    """A canvas with the photo's aspect ratio and a physical size.

    Geometry inside brushbot is in *canvas units*: x in [0, 1] across the width and
    y in [0, aspect] down the height (aspect = height / width), so distances are isotropic.
    """

    width_mm: float = DEFAULT_WIDTH_MM
    aspect: float = 1.0
    background: tuple[float, float, float] = (1.0, 1.0, 1.0)

    def __post_init__(self) -> None:
        if self.width_mm <= 0:
            raise ValueError("canvas width must be positive")
        if not 0.01 < self.aspect < 100:
            raise ValueError(f"unreasonable aspect ratio {self.aspect}")

    @property
    def height_mm(self) -> float:
        return self.width_mm * self.aspect

    @property
    def height(self) -> float:
        """Height in canvas units."""
        return self.aspect

    def pixel_size(self, width_px: int) -> tuple[int, int]:
        """(height, width) in pixels for a raster ``width_px`` wide."""
        return max(1, round(width_px * self.aspect)), int(width_px)
