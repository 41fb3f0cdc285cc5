"""Where a planner's content mask comes from: the VGG content mask or the user's own image."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from brushbot.objectives.losses import uses_mask


def needs_mask(planner: object, reward: str | None) -> bool:
    """Whether painting with this planner needs a content mask of the photo."""
    spec = getattr(getattr(planner, "policy", None), "spec", None)
    return bool(getattr(spec, "use_mask", False)) or (reward is not None and uses_mask(reward))


def photo_mask(image: np.ndarray) -> np.ndarray:
    """The VGG content mask of the whole working photo, as the policies saw it in training; tiles
    take their crop of it (importance relative to the whole picture)."""
    from brushbot.agent.observation import MASK_SHORT_SIDE
    from brushbot.perception.content_mask import content_mask

    return content_mask(image, image.shape[:2], precision="auto", short_side=MASK_SHORT_SIDE)


#: The weight of the user mask's black part: a mask weights the effort, it does not cut the
#: canvas. With 0 a black/white mask left the black part as bare paper crossed by random strokes
#: (astronaut, face-ellipse mask: MSE 0.254 with the policy planner, 0.328 with search cm-l2).
MASK_FLOOR = 0.25


def user_mask(path: Path | None, size: tuple[int, int]) -> np.ndarray | None:
    """The user's own mask image (white = important) at ``size`` = (H, W), in [MASK_FLOOR, 1]."""
    if path is None:
        return None
    from brushbot.perception.content_mask import load_mask_image

    return MASK_FLOOR + (1.0 - MASK_FLOOR) * load_mask_image(path, size)
