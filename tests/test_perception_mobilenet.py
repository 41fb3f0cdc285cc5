"""The MobileNetV2 port classifies known photos as torchvision's model does."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from skimage import data

from brushbot.core.image_io import load_image
from brushbot.perception.mobilenet_v2 import load_mobilenet_v2

EXAMPLES = Path(__file__).parents[1] / "examples"
#: ImageNet class indices.
MILITARY_UNIFORM, ESPRESSO, CATS = 652, 967, {281, 282, 285}  # tabby, tiger cat, Egyptian cat


pytestmark = pytest.mark.usefixtures("one_thread")


def _top(image: np.ndarray) -> list[int]:
    x = torch.from_numpy(np.ascontiguousarray(image, dtype=np.float32)).permute(2, 0, 1)[None]
    with torch.no_grad():
        return load_mobilenet_v2()(x)[0].topk(3).indices.tolist()


def test_imagenet_classes_of_known_photos() -> None:
    assert _top(load_image(EXAMPLES / "grace_hopper.jpg"))[0] == MILITARY_UNIFORM
    assert _top(data.coffee() / 255.0)[0] == ESPRESSO
    assert set(_top(data.chelsea() / 255.0)) <= CATS


def test_embedding_shape_and_batch_consistency() -> None:
    rng = np.random.default_rng(0)
    x = torch.from_numpy(rng.random((3, 3, 128, 128), dtype=np.float32))
    net = load_mobilenet_v2()
    with torch.no_grad():
        together = net.embed(x)
        alone = torch.cat([net.embed(x[i : i + 1]) for i in range(3)])
    assert together.shape == (3, 1280)
    torch.testing.assert_close(together, alone, atol=1e-4, rtol=1e-4)
