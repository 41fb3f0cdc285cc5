"""What the serial link costs in time, and which moves hide that cost in the board's queue.

A move line takes ~4 ms on the wire at 115200 baud and a USB-serial bridge adds about a
millisecond each way. A move sent while the board still runs earlier ones waits in its queue and
starts in the frame after them: the link costs nothing. A move sent only after the previous one
was acknowledged finds the board idle for a full round trip. The runner sends every move ahead
except the first after a prompt (a human mixes paint, nothing runs), so the estimate charges the
round trip only there; the simulator models the same wire so the estimate can be checked.
"""

from __future__ import annotations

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


def step_times(plan: Plan, link: LinkTiming = LinkTiming(),
               start_cdeg: tuple[int, ...] = servo.BOOT_CDEG) -> np.ndarray:
    """Seconds per step on the board's clock: the firmware's frames for each move, plus a round
    trip where the move could not be sent ahead (0 for prompts)."""
    cdeg = np.round(plan.servo * 100).astype(np.int64)
    ahead = sent_ahead(plan)
    out = np.zeros(len(plan.steps))
    prev = np.asarray(start_cdeg, dtype=np.int64)
    for k, s in enumerate(plan.steps):
        if s.kind == "prompt":
            continue
        out[k] = servo.move_frames(prev, cdeg[k], s.speed) * servo.FRAME_S + (0.0 if ahead[k] else link.round_trip_s)
        prev = cdeg[k]
    return out

