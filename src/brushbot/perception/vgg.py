"""VGG-16 up to pool3 (torchvision's ``features[:17]``), the content-mask feature extractor.

The weights are the first seven conv layers of torchvision's ImageNet VGG-16, the network the paper
used, converted once by ``tools/convert_vgg.py`` (``weights/vgg16_imagenet_l17.md``).
Input as torchvision's: RGB in [0, 1], normalised by ImageNet's channel mean and standard deviation;
3×3 convs with zero padding, 2×2 max pools with floor rounding, as in ``torchvision.models.vgg16``.
"""

from __future__ import annotations

from functools import lru_cache

import torch
from torch import nn

from brushbot.perception.weights_path import weights_file

#: torchvision's ImageNet normalisation (RGB).
IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)
#: Conv layers in order, with their channel counts; ``None`` marks a 2×2 max pool.
LAYOUT: tuple[tuple[str, int, int] | None, ...] = (
    ("conv1_1", 3, 64), ("conv1_2", 64, 64), None,
    ("conv2_1", 64, 128), ("conv2_2", 128, 128), None,
    ("conv3_1", 128, 256), ("conv3_2", 256, 256), ("conv3_3", 256, 256), None,
)
CONV_NAMES = tuple(spec[0] for spec in LAYOUT if spec is not None)
WEIGHTS_NAME = "vgg16_imagenet_l17.pt"


class VGG16Layer17(nn.Module):
    """conv1_1 … conv3_3 with ReLUs and three max pools: 256 channels at 1/8 of the input size."""

    def __init__(self) -> None:
        super().__init__()
        self.convs = nn.ModuleDict(
            {name: nn.Conv2d(cin, cout, 3, padding=1) for name, cin, cout in filter(None, LAYOUT)}
        )
        self.register_buffer("mean", torch.tensor(IMAGENET_MEAN).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("std", torch.tensor(IMAGENET_STD).view(1, 3, 1, 1), persistent=False)

    def preprocess(self, rgb: torch.Tensor) -> torch.Tensor:
        """RGB in [0, 1] ``(B, 3, H, W)`` → ImageNet-normalised input."""
        return (rgb - self.mean) / self.std

    def layers(self, x: torch.Tensor) -> list[tuple[str, torch.Tensor]]:
        """Every layer's output (after its ReLU) for already preprocessed input: for port checks."""
        out, pool = [], 0
        for spec in LAYOUT:
            if spec is None:
                pool += 1
                x = nn.functional.max_pool2d(x, 2, 2)
                out.append((f"pool{pool}", x))
            else:
                x = torch.relu(self.convs[spec[0]](x))
                out.append((spec[0], x))
        return out

    def forward(self, rgb: torch.Tensor) -> torch.Tensor:
        x = self.preprocess(rgb)
        for spec in LAYOUT:
            if spec is None:
                x = nn.functional.max_pool2d(x, 2, 2)
            else:
                x = torch.relu(self.convs[spec[0]](x))
        return x


def load_state(path: str) -> dict[str, torch.Tensor]:
    """A converted state dict; ``weights_only`` so a file can hold tensors and nothing executable."""
    return torch.load(path, map_location="cpu", weights_only=True)


@lru_cache(maxsize=4)
def load_vgg(device: str = "cpu") -> VGG16Layer17:
    """The converted network, in eval mode with frozen weights; cached per device."""
    net = VGG16Layer17()
    net.load_state_dict(load_state(str(weights_file(WEIGHTS_NAME))))
    net.eval().requires_grad_(False)
    return net.to(device)
