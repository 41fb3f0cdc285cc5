"""A bounded replay buffer of painting transitions, stored compactly (uint8 canvases).

Targets and masks are stored as dataset indices, not pixels, so 20,000 transitions at 64² take
about 0.5 GB — far under the 4 GB bound. The buffer lives on the training device, so a sampled
minibatch never crosses to it; its state is handed out on the CPU, where checkpoints load anywhere.
"""

from __future__ import annotations

import torch


class ReplayBuffer:
    def __init__(self, capacity: int, size: int, strokes: int, params: int,
                 device: str | torch.device = "cpu") -> None:
        self.capacity = capacity
        self.device = torch.device(device)
        self.canvas0 = torch.zeros(capacity, 3, size, size, dtype=torch.uint8, device=device)
        self.canvas1 = torch.zeros(capacity, 3, size, size, dtype=torch.uint8, device=device)
        self.target = torch.zeros(capacity, dtype=torch.long, device=device)
        self.step = torch.zeros(capacity, dtype=torch.long, device=device)
        self.action = torch.zeros(capacity, strokes, params, device=device)
        self.pos = 0
        self.full = False

    def __len__(self) -> int:
        return self.capacity if self.full else self.pos

    @staticmethod
    def _u8(x: torch.Tensor) -> torch.Tensor:
        return (x.clamp(0, 1) * 255 + 0.5).to(torch.uint8)

    def add(self, canvas0: torch.Tensor, canvas1: torch.Tensor, target: torch.Tensor,
            step: torch.Tensor, action: torch.Tensor) -> None:
        n = len(canvas0)
        idx = (torch.arange(n, device=self.device) + self.pos) % self.capacity
        self.canvas0[idx] = self._u8(canvas0)
        self.canvas1[idx] = self._u8(canvas1)
        self.target[idx] = target
        self.step[idx] = step
        self.action[idx] = action
        self.full = self.full or self.pos + n >= self.capacity
        self.pos = (self.pos + n) % self.capacity

    def sample(self, batch: int, generator: torch.Generator) -> tuple[torch.Tensor, ...]:
        """A minibatch drawn with ``generator``, which must be on the buffer's device."""
        idx = torch.randint(len(self), (batch,), generator=generator, device=self.device)
        return (self.canvas0[idx].float() / 255, self.canvas1[idx].float() / 255,
                self.target[idx], self.step[idx], self.action[idx])

    def state_dict(self) -> dict:
        n = len(self)
        names = ("canvas0", "canvas1", "target", "step", "action")
        return {**{k: getattr(self, k)[:n].to("cpu", copy=True) for k in names}, "pos": self.pos, "full": self.full}

    def load_state_dict(self, state: dict) -> None:
        n = len(state["target"])
        for name in ("canvas0", "canvas1", "target", "step", "action"):
            getattr(self, name)[:n] = state[name].to(self.device)
        self.pos, self.full = state["pos"], state["full"]
