"""Fault injection for the simulated link: what real USB serial links and Arduinos do to a job.

Probabilities apply per reply; ``reset``/``disconnect`` name the world-wide count of executed
moves at which the board resets mid-move or the cable is pulled right after a move completes.
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field


@dataclass
class Faults:
    drop: float = 0.0  #: a reply is lost
    garbage: float = 0.0  #: a reply arrives corrupted
    noise: float = 0.0  #: a line of line noise arrives unasked
    latency: float = 0.0  #: a reply is held back by ``latency_s``
    latency_s: float = 0.3
    drop_cmd: float = 0.0  #: a command never reaches the board
    reset: set[int] = field(default_factory=set)  #: move counts at which the board resets mid-move
    disconnect: set[int] = field(default_factory=set)  #: move counts after which the cable is pulled
    seed: int = 0

    def __post_init__(self) -> None:
        self.rng = random.Random(self.seed)

    def hit(self, p: float) -> bool:
        return p > 0 and self.rng.random() < p

    def corrupt(self, line: bytes) -> bytes:
        b = bytearray(line)
        for _ in range(self.rng.randint(1, 3)):
            b[self.rng.randrange(len(b))] = self.rng.randrange(1, 256)
        return bytes(b).replace(b"\n", b"~")

    @classmethod
    def from_query(cls, q: dict[str, list[str]]) -> Faults:
        def f(name: str, default: float = 0.0) -> float:
            return float(q[name][0]) if name in q else default

        def counts(name: str) -> set[int]:
            return {int(v) for item in q.get(name, []) for v in item.split(",") if v}

        return cls(drop=f("drop"), garbage=f("garbage"), noise=f("noise"), latency=f("latency"),
                   latency_s=f("latency_s", 0.3), drop_cmd=f("drop_cmd"), reset=counts("reset"),
                   disconnect=counts("disconnect"), seed=int(f("seed")))
