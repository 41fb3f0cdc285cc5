"""A bounded replay buffer of painting transitions, stored compactly (uint8 canvases).

Targets and masks are stored as dataset indices, not pixels, so 20,000 transitions at 64² take
about 0.5 GB — far under the 4 GB bound.
"""

from __future__ import annotations

import torch


class ReplayBuffer:
    def __init__(self, capacity: int, size: int, strokes: int, params: int) -> None:
        self.capacity = capacity
        self.canvas0 = torch.zeros(capacity, 3, size, size, dtype=torch.uint8)
        self.canvas1 = torch.zeros(capacity, 3, size, size, dtype=torch.uint8)
        self.target = torch.zeros(capacity, dtype=torch.long)
        self.step = torch.zeros(capacity, dtype=torch.long)
        self.action = torch.zeros(capacity, strokes, params)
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
        idx = (torch.arange(n) + self.pos) % self.capacity
        self.canvas0[idx] = self._u8(canvas0)
        self.canvas1[idx] = self._u8(canvas1)
        self.target[idx] = target
        self.step[idx] = step
        self.action[idx] = action
        self.full = self.full or self.pos + n >= self.capacity
        self.pos = (self.pos + n) % self.capacity

    def sample(self, batch: int, generator: torch.Generator) -> tuple[torch.Tensor, ...]:
        idx = torch.randint(len(self), (batch,), generator=generator)
        return (self.canvas0[idx].float() / 255, self.canvas1[idx].float() / 255,
                self.target[idx], self.step[idx], self.action[idx])

    def state_dict(self) -> dict:
        n = len(self)
        return {"canvas0": self.canvas0[:n].clone(), "canvas1": self.canvas1[:n].clone(),
                "target": self.target[:n].clone(), "step": self.step[:n].clone(),
                "action": self.action[:n].clone(), "pos": self.pos, "full": self.full}

    def load_state_dict(self, state: dict) -> None:
        n = len(state["target"])
        for name in ("canvas0", "canvas1", "target", "step", "action"):
            getattr(self, name)[:n] = state[name]
        self.pos, self.full = state["pos"], state["full"]
