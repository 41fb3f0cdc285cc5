"""What every planner provides: strokes for a batch of square-pixel target canvases."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import torch

from brushbot.core.brush import Brush

#: ``progress(done, total)`` in strokes.
Progress = Callable[[int, int], None]


@dataclass
class Plan:
    """Strokes for a batch: control points ``(B, N, 3, 2)`` in canvas units, colours ``(B, N, 3)``."""

    ctrl: torch.Tensor
    rgb: torch.Tensor
    canvas: torch.Tensor  # (B, 3, H, W) the planner's own final render


class Planner(Protocol):
    name: str
    #: The paper's loss it paints for (the policy planner: the one its network was trained with).
    reward: str

    @property
    def uses_mask(self) -> bool:
        """Whether painting needs the photo's content mask."""
        ...

    def plan(self, targets: torch.Tensor, strokes: int, brush: Brush, *,
             masks: torch.Tensor | None = None, canvas: torch.Tensor | None = None,
             progress: Progress | None = None, palette: torch.Tensor | None = None) -> Plan:
        """Paint ``targets`` ``(B, 3, H, W)`` (width = 1 canvas unit) with ``strokes`` strokes each,
        starting from ``canvas`` (white when None); with ``palette`` ``(K, 3)``, in those paints."""
        ...


def require_pixel_loss(planner: str, loss: str) -> None:
    """Pixel planners score strokes by a pixel loss; the gan reward needs its discriminator."""
    from brushbot.core.errors import InputError
    from brushbot.objectives.losses import pixel_losses

    if loss not in pixel_losses():
        raise InputError(f"the {planner} planner scores strokes by a pixel loss ({', '.join(pixel_losses())}); "
                         f"{loss!r} is not one (gan needs its discriminator: use --planner policy --policy gan)")
