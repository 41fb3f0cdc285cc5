"""The GAN reward's critic: a WGAN-GP discriminator on (target, canvas) pairs.

Five 5×5 stride-2 convolutions on the 6-channel pair, as in LearningToPaint; trained alongside the
painter with gradient penalty λ = 10 and Adam 3e-4, β = (0.5, 0.999). The reward's loss is
L = 1 − D(c, y), so the reward of a step is D(c_{t+1}, y) − D(c_t, y).
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn.utils.parametrizations import weight_norm

GP_LAMBDA = 10.0


class Discriminator(nn.Module):
    def __init__(self, width: int = 16) -> None:
        super().__init__()
        chans = [6, width, width * 2, width * 4, width * 8]
        layers: list[nn.Module] = []
        for a, b in zip(chans[:-1], chans[1:], strict=True):
            layers += [weight_norm(nn.Conv2d(a, b, 5, stride=2, padding=2)), nn.LeakyReLU(0.2, inplace=True)]
        layers.append(weight_norm(nn.Conv2d(chans[-1], 1, 5, stride=2, padding=2)))
        self.net = nn.Sequential(*layers)

    def forward(self, target: torch.Tensor, canvas: torch.Tensor) -> torch.Tensor:
        """Score per sample ``(B,)``: higher means the canvas looks more like the target."""
        return self.net(torch.cat([target, canvas], dim=1)).flatten(1).mean(dim=1)


def gan_loss(disc: Discriminator, canvas: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """L = 1 − D(c, y) per sample."""
    return 1.0 - disc(target, canvas)


def discriminator_step(disc: Discriminator, opt: torch.optim.Optimizer, canvas: torch.Tensor,
                       target: torch.Tensor, generator: torch.Generator | None = None) -> float:
    """One WGAN-GP update: real pairs are (y, y), fake pairs (y, canvas)."""
    canvas, target = canvas.detach(), target.detach()
    real = disc(target, target)
    fake = disc(target, canvas)
    eps = torch.rand(len(canvas), 1, 1, 1, generator=generator, device=canvas.device)
    mix = (eps * target + (1 - eps) * canvas).requires_grad_(True)
    score = disc(target, mix)
    grad = torch.autograd.grad(score.sum(), mix, create_graph=True)[0]
    gp = ((grad.flatten(1).norm(dim=1) - 1.0) ** 2).mean()
    loss = fake.mean() - real.mean() + GP_LAMBDA * gp
    opt.zero_grad(set_to_none=True)
    loss.backward()
    opt.step()
    return float(loss.detach())
