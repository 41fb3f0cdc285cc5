"""What the serial link costs in time, and which moves hide that cost in the board's queue.

A move line takes ~4 ms on the wire at 115200 baud and a USB-serial bridge adds about a
millisecond each way. A move sent while the board still runs earlier ones waits in its queue and
starts in the frame after them: the link costs nothing. A move sent only after the previous one
was acknowledged finds the board idle for a full round trip. The runner sends every move ahead
except the first after a prompt (a human mixes paint, nothing runs), so the estimate charges the
round trip only there; the simulator models the same wire so the estimate can be checked.

Moves ramp up and down (firmware/motion.c, servo.profile); a move whose successor is already
queued when it starts keeps its speed through the corner, so a move's time depends on its
neighbours: the first move after a prompt starts alone and stops, those sent ahead flow.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from brushbot.robot import servo
from brushbot.robot.plan import Plan

#: Bytes of a move line (``12345 M 90.00 … 30.0 12344``) and of its reply (``ok 12345``).
MOVE_LINE_BYTES = 52
REPLY_BYTES = 9


@dataclass(frozen=True)
class LinkTiming:
    """The serial link between host and board."""

    baud: int = 115200  #: the firmware's UART rate
    usb_s: float = 0.001  #: one-way latency of the USB-serial bridge and the host's driver

    def line_s(self, n_bytes: int) -> float:
        """Seconds from the first byte sent to the last byte heard (8N1: 10 bits a byte)."""
        return n_bytes * 10.0 / self.baud + self.usb_s

    @property
    def round_trip_s(self) -> float:
        """A move sent after the previous one's reply: the board idles this long between them."""
        return self.line_s(MOVE_LINE_BYTES) + self.line_s(REPLY_BYTES)


def sent_ahead(plan: Plan) -> np.ndarray:
    """Per step, whether the runner sends it while the board still runs the step before (every
    move but the first of the job and the first after a prompt)."""
    kinds = [s.kind for s in plan.steps]
    out = np.zeros(len(kinds), dtype=bool)
    for k in range(1, len(kinds)):
        out[k] = kinds[k] != "prompt" and kinds[k - 1] != "prompt"
    return out


def streamed_frames(plan: Plan, start_cdeg: tuple[int, ...] = servo.BOOT_CDEG) -> Iterator[tuple[int, np.ndarray]]:
    """Each move's frames as the board runs the streamed plan, ``(step, (n + 1, 6) cdeg)`` with
    the move's start first: ramped, and through the corner into the next move where that one was
    queued in time (sent ahead, and not the first after a prompt)."""
    cdeg = np.round(plan.servo * 100).astype(np.int64)
    ahead = sent_ahead(plan)
    prev = np.asarray(start_cdeg, dtype=np.int64)
    step = 0
    for k, s in enumerate(plan.steps):
        if s.kind == "prompt":
            continue
        if not ahead[k]:
            step = 0  # the board stood idle, waiting for this line
        flows = ahead[k] and k + 1 < len(plan.steps) and ahead[k + 1]
        leave = servo.exit_step(prev, cdeg[k], s.speed, cdeg[k + 1], plan.steps[k + 1].speed) if flows else 0
        frames, step = servo.profile(prev, cdeg[k], s.speed, step, leave)
        yield k, frames
        prev = cdeg[k]


def step_times(plan: Plan, link: LinkTiming = LinkTiming(),
               start_cdeg: tuple[int, ...] = servo.BOOT_CDEG) -> np.ndarray:
    """Seconds per step on the board's clock: the firmware's frames for each move, plus a round
    trip where the move could not be sent ahead (0 for prompts)."""
    ahead = sent_ahead(plan)
    out = np.zeros(len(plan.steps))
    for k, frames in streamed_frames(plan, start_cdeg):
        out[k] = (len(frames) - 1) * servo.FRAME_S + (0.0 if ahead[k] else link.round_trip_s)
    return out
