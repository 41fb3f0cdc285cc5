"""Servo arithmetic shared with the firmware, so the simulator moves exactly like the real board.

Angles travel as centidegrees; the firmware turns them into Timer1 ticks of 0.5 µs with the Arduino
Servo library's mapping (0° = 544 µs, 180° = 2400 µs). One tick is 0.048°, about 0.3 mm at the
Braccio's full reach — the resolution whole-degree firmware lacked by a factor of 20.
"""

from __future__ import annotations

import numpy as np

MIN_US, MAX_US = 544, 2400
TICKS_PER_US = 2
TICK0 = MIN_US * TICKS_PER_US  # 1088
TICK_SPAN = (MAX_US - MIN_US) * TICKS_PER_US  # 3712
#: A servo frame: the firmware interpolates moves once per 20 ms frame.
FRAME_S = 0.020
#: The pose the firmware drives to on every reset: upright, gripper closed on the brush.
BOOT_CDEG = (9000, 9000, 9000, 9000, 9000, 7300)


def cdeg_to_ticks(cdeg: np.ndarray | int) -> np.ndarray:
    """Integer rounding identical to firmware/servo.c: ``(cdeg·3712 + 9000) / 18000``."""
    c = np.asarray(cdeg, dtype=np.int64)
    return TICK0 + (c * TICK_SPAN + 9000) // 18000


def ticks_to_deg(ticks: np.ndarray) -> np.ndarray:
    """The angle a servo actually takes for a pulse (what the simulator feeds into FK)."""
    return (np.asarray(ticks, dtype=np.float64) - TICK0) * 180.0 / TICK_SPAN


def move_frames(start_cdeg: np.ndarray, end_cdeg: np.ndarray, speed_deg_s: float) -> int:
    """Frames a synchronised move takes: the largest joint change at ``speed`` (firmware/motion.c)."""
    delta = int(np.max(np.abs(np.asarray(end_cdeg, np.int64) - np.asarray(start_cdeg, np.int64))))
    per_frame = max(1, int(round(speed_deg_s * 100 * FRAME_S)))  # cdeg per frame
    return max(1, -(-delta // per_frame))


def interpolate(start: np.ndarray, end: np.ndarray, k: np.ndarray, n: int) -> np.ndarray:
    """Positions (cdeg) after frame ``k`` of ``n``: ``start + (end − start)·k / n`` in integers."""
    s = np.asarray(start, np.int64)
    d = np.asarray(end, np.int64) - s
    k = np.asarray(k, np.int64)[..., None]
    return s + np.trunc(d * k / n).astype(np.int64)
