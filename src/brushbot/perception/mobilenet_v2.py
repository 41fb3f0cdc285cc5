"""MobileNetV2 (Sandler et al. 2018) with torchvision's ImageNet weights, for feature distances.

A pure ImageNet backbone (unlike the edge-tuned VGG-16 of the content mask), so its pooled
1280-d features play the role Inception-v3's play in FID. The module layout mirrors torchvision's
so its state dict loads unchanged; the classifier is kept so the port can be checked on ImageNet
classes (``tests/test_perception_mobilenet.py``).
"""

from __future__ import annotations

from functools import lru_cache

import torch
import torch.nn.functional as F
from torch import nn

from brushbot.perception.weights_path import weights_file

WEIGHTS_NAME = "mobilenet_v2-b0353104.pth"
IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)
#: (expansion t, channels c, repeats n, first stride s), as in the paper's Table 2.
SETTINGS = ((1, 16, 1, 1), (6, 24, 2, 2), (6, 32, 3, 2), (6, 64, 4, 2), (6, 96, 3, 1), (6, 160, 3, 2),
            (6, 320, 1, 1))


def conv_bn_relu(cin: int, cout: int, kernel: int = 3, stride: int = 1, groups: int = 1) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(cin, cout, kernel, stride, (kernel - 1) // 2, groups=groups, bias=False),
                         nn.BatchNorm2d(cout), nn.ReLU6(inplace=True))


class InvertedResidual(nn.Module):
    def __init__(self, cin: int, cout: int, stride: int, expand: int) -> None:
        super().__init__()
        hidden = cin * expand
        layers: list[nn.Module] = [] if expand == 1 else [conv_bn_relu(cin, hidden, 1)]
        layers += [conv_bn_relu(hidden, hidden, 3, stride, groups=hidden),
                   nn.Conv2d(hidden, cout, 1, bias=False), nn.BatchNorm2d(cout)]
        self.conv = nn.Sequential(*layers)
        self.residual = stride == 1 and cin == cout

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + self.conv(x) if self.residual else self.conv(x)


class MobileNetV2(nn.Module):
    def __init__(self) -> None:
        super().__init__()
        layers: list[nn.Module] = [conv_bn_relu(3, 32, stride=2)]
        cin = 32
        for t, c, n, s in SETTINGS:
            for i in range(n):
                layers.append(InvertedResidual(cin, c, s if i == 0 else 1, t))
                cin = c
        layers.append(conv_bn_relu(cin, 1280, 1))
        self.features = nn.Sequential(*layers)
        self.classifier = nn.Sequential(nn.Dropout(0.2), nn.Linear(1280, 1000))
        self.register_buffer("mean", torch.tensor(IMAGENET_MEAN).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("std", torch.tensor(IMAGENET_STD).view(1, 3, 1, 1), persistent=False)

    def embed(self, rgb: torch.Tensor, size: int = 224) -> torch.Tensor:
        """RGB [0, 1] ``(B, 3, H, W)`` → pooled features ``(B, 1280)`` (resized to ``size``², ImageNet-normalised)."""
        x = F.interpolate(rgb.float(), size=(size, size), mode="bilinear", align_corners=False,
                          antialias=max(rgb.shape[-2:]) > size)
        x = ((x - self.mean) / self.std).contiguous(memory_format=torch.channels_last)
        return self.features(x).mean(dim=(2, 3))

    def forward(self, rgb: torch.Tensor) -> torch.Tensor:
        """ImageNet logits ``(B, 1000)``."""
        return self.classifier(self.embed(rgb))


@lru_cache(maxsize=2)
def load_mobilenet_v2(device: str = "cpu") -> MobileNetV2:
    net = MobileNetV2()
    state = torch.load(weights_file(WEIGHTS_NAME), map_location="cpu", weights_only=True)
    net.load_state_dict(state, strict=True)
    return net.eval().requires_grad_(False).to(device).to(memory_format=torch.channels_last)
