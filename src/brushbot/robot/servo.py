"""Servo arithmetic shared with the firmware, so the simulator moves exactly like the real board.

Angles travel as centidegrees; the firmware turns them into Timer1 ticks of 0.5 µs with the Arduino
Servo library's mapping (0° = 544 µs, 180° = 2400 µs). One tick is 0.048°, about 0.3 mm at the
Braccio's full reach — the resolution whole-degree firmware lacked by a factor of 20.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

MIN_US, MAX_US = 544, 2400
TICKS_PER_US = 2
TICK0 = MIN_US * TICKS_PER_US  # 1088
TICK_SPAN = (MAX_US - MIN_US) * TICKS_PER_US  # 3712
#: A servo frame: the firmware interpolates moves once per 20 ms frame.
FRAME_S = 0.020
#: How much the leading joint's step may change from one frame to the next, cdeg per frame²
#: (firmware/config.h MAX_ACCEL: 24 cdeg per 20 ms frame per frame is 600 °/s²).
ACCEL = 24
#: The pose the firmware drives to on every reset: upright, gripper closed on the brush.
BOOT_CDEG = (9000, 9000, 9000, 9000, 9000, 7300)


def cdeg_to_ticks(cdeg: np.ndarray | int) -> np.ndarray:
    """Integer rounding identical to firmware/servo.c: ``(cdeg·3712 + 9000) / 18000``."""
    c = np.asarray(cdeg, dtype=np.int64)
    return TICK0 + (c * TICK_SPAN + 9000) // 18000


def ticks_to_deg(ticks: np.ndarray) -> np.ndarray:
    """The angle a servo actually takes for a pulse (what the simulator feeds into FK)."""
    return (np.asarray(ticks, dtype=np.float64) - TICK0) * 180.0 / TICK_SPAN


def per_frame(speed_deg_s: float) -> int:
    """The leading joint's top speed in cdeg per frame (firmware/motion.c ``(speed10 + 2) / 5``)."""
    return max(1, int(round(speed_deg_s * 100 * FRAME_S)))


def _room(u: int, exit_step: int) -> int:
    """Centidegrees the steps ``u, u − ACCEL, …`` cover while still above ``exit_step``: how far a
    move needs to slow from a step of ``u`` to its exit."""
    if u <= exit_step:
        return 0
    k = (u - exit_step + ACCEL - 1) // ACCEL
    return k * u - ACCEL * k * (k - 1) // 2


def max_step(left: int, exit_step: int, cap: int) -> int:
    """The longest step (≤ ``cap``, ≤ ``left``) after which the move can still slow to
    ``exit_step`` by ACCEL a frame within what is left (a binary search, as the firmware)."""
    lo, hi = 1, max(1, min(cap, left))
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if mid + _room(mid - ACCEL, exit_step) <= left:
            lo = mid
        else:
            hi = mid - 1
    return lo


@lru_cache(maxsize=65536)
def lead_steps(dist: int, top: int, entry: int, exit_step: int) -> tuple[int, ...]:
    """The leading joint's step in each frame of a move of ``dist`` cdeg: up by at most ACCEL a
    frame from ``entry``, never over ``top``, down in time to leave at ``exit_step`` or less."""
    if dist <= 0:
        return (0,)
    out, done, step = [], 0, entry
    while done < dist:
        step = max_step(dist - done, exit_step, min(step + ACCEL, top))
        done += step
        out.append(step)
    return tuple(out)


def junction(d_in: np.ndarray, d_out: np.ndarray) -> int:
    """The fastest step the leading joint may carry from a move of joint changes ``d_in`` into one
    of ``d_out``: no joint's speed jumps by more than ACCEL at the corner (grbl's junction
    deviation, in joint space). 65535 when both go the same way."""
    a, b = np.asarray(d_in, np.int64), np.asarray(d_out, np.int64)
    da, db = int(np.max(np.abs(a))), int(np.max(np.abs(b)))
    m = int(np.max(np.abs(b * da - a * db)))
    return 65535 if m == 0 else min(65535, ACCEL * da * db // m)


def exit_step(start: np.ndarray, end: np.ndarray, speed: float, nxt: np.ndarray | None,
              nxt_speed: float = 0.0) -> int:
    """The step a move may leave at when the move after it is already queued as it starts (0 if
    not): within both top speeds, the corner's limit, and what the next move can stop from."""
    if nxt is None:
        return 0
    d_in = np.asarray(end, np.int64) - np.asarray(start, np.int64)
    d_out = np.asarray(nxt, np.int64) - np.asarray(end, np.int64)
    dist = int(np.max(np.abs(d_out)))
    if dist == 0 or not np.any(d_in):
        return 0
    top = min(per_frame(speed), per_frame(nxt_speed))
    return min(top, junction(d_in, d_out), max_step(dist, 0, per_frame(nxt_speed)))


def profile(start: np.ndarray, end: np.ndarray, speed: float, entry: int = 0,
            exit_at: int = 0) -> tuple[np.ndarray, int]:
    """Positions (cdeg) after each frame of a move, ``(n + 1, 6)`` with the start first, and the
    leading joint's last step (the next move's entry): every joint at ``start + d·done / dist``
    in integers, so all of them arrive together (firmware/motion.c)."""
    s = np.asarray(start, np.int64)
    d = np.asarray(end, np.int64) - s
    dist = int(np.max(np.abs(d)))
    steps = lead_steps(dist, per_frame(speed), int(entry), int(exit_at))
    if dist == 0:
        return np.stack([s, s + d]), 0
    done = np.concatenate([[0], np.cumsum(steps)])[:, None]
    x = d[None, :] * done
    return s + np.sign(x) * (np.abs(x) // dist), steps[-1]
