"""The firmware's behaviour in Python (mirrors firmware/main.c line for line where it matters).

Moves run in virtual time, the world being swept through every 20 ms frame and the virtual clock
advancing by the move's duration. A move that arrives (``arrival_s``, set by the simulated wire)
before the ones ahead of it have finished waits in the queue and follows them without a dwell, as
on the board; one that arrives with the queue full is refused (``err 5``), as motion.c does.

Whether a move stops at its end or carries its speed into the next depends on whether the next
one was queued when it started, so with a wire the last move received waits (``pending``) until
the next line tells: a move arriving before it started gives it a corner; anything else, or the
host waiting for a reply (:meth:`flush`), makes it stop. Without a wire every move runs at once.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from brushbot.robot import servo
from brushbot.robot.calibration import LIMITS
from brushbot.robot.protocol import (
    ERR_BUSY,
    ERR_HELD,
    ERR_ORDER,
    ERR_RANGE,
    ERR_SYNTAX,
    ERR_TOOLONG,
    ERR_UNKNOWN,
    MAX_LINE,
    PROTOCOL_VERSION,
    QUEUE,
)
from brushbot.robot.sim.world import World

FIRMWARE_VERSION = "1.1.0"
#: Completed move numbers the firmware remembers for retransmissions (motion.c RECENT).
RECENT = 8
DEFAULT_WATCHDOG_MS = 5000
LIFT_SPEED = 30.0


def _cdeg(text: str) -> int:
    """Parse ``[-]d[.dd]`` into hundredths exactly as the firmware does (no floats)."""
    neg = text.startswith("-")
    t = text[1:] if neg else text
    whole, _, frac = t.partition(".")
    if not whole.isdigit() or (frac and not frac.isdigit()) or len(frac) > 2 or len(whole) > 5:
        raise ValueError(text)
    v = int(whole) * 100 + int((frac + "00")[:2])
    return -v if neg else v


class Firmware:
    """One boot of the board: state is lost on reset, the world is not."""

    def __init__(self, world: World, emit: Callable[[str], None],
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.world, self.emit, self.clock = world, emit, clock
        self.skew = 0.0  # virtual seconds spent moving (and idling for the wire)
        self.arrival_s: float | None = None  # board time the line being handled arrived
        #: the wire's count of a move line arriving at board time ``a`` when the board is busy
        #: until ``b``; returns how long the board idled for it (LinkClock.move_arrived)
        self.arrived: Callable[[float, float], float] = lambda a, b: max(0.0, a - b)
        self.boot()

    def now(self) -> float:
        return self.clock() + self.skew

    def boot(self) -> None:
        self.pos = np.array(servo.BOOT_CDEG, dtype=np.int64)
        self.last_done = 0
        self.last_accepted = 0
        self.recent: list[int] = []
        self.held = False
        self.wd_ms = DEFAULT_WATCHDOG_MS
        self.lift = np.zeros(6, dtype=np.int64)
        self.last_activity = self.now()
        self.spans: list[tuple[float, float]] = []  # (start, end) board times of recent host moves
        self.step = 0  # the leading joint's step in the last frame (cdeg): 0 standing still
        #: the move accepted last and not run yet: (seq, target, speed, board time it starts)
        self.pending: tuple[int, np.ndarray, float, float] | None = None
        self.buf = b""
        self.emit(f"brushbot-braccio fw={FIRMWARE_VERSION} proto={PROTOCOL_VERSION}")

    def reset(self, from_pose: np.ndarray | None = None) -> None:
        """Power glitch or DTR: the servos swing from wherever they are to the boot pose."""
        self.flush()  # what was queued ran before the power went
        start = self.pos if from_pose is None else from_pose
        self.world.events["resets"] += 1
        self.world.sweep(np.stack([start, np.array(servo.BOOT_CDEG)]), complete=False)
        self.boot()

    # --- time ------------------------------------------------------------------------------
    def tick(self) -> None:
        """Watchdog: silent host and idle, unheld arm for ``wd_ms`` → lift the brush and hold."""
        busy = self.pending is not None or self.held
        if not busy and self.wd_ms and (self.now() - self.last_activity) * 1000 > self.wd_ms:
            self.emit("# watchdog: host silent, brush up, hold")
            target = self._clamp(self.pos + self.lift)
            self.held = True
            self.step = 0
            self._run(target, LIFT_SPEED)

    # --- input -----------------------------------------------------------------------------
    def receive(self, data: bytes, before_line: Callable[[bytes], bool] | None = None) -> None:
        self.tick()
        self.last_activity = self.now()
        self.buf += data
        while b"\n" in self.buf:
            line, self.buf = self.buf.split(b"\n", 1)
            if before_line is not None and not before_line(line):
                continue
            self.line(line.rstrip(b"\r"))
        if len(self.buf) > MAX_LINE:
            self.buf = b""
            self.emit(f"err 0 {ERR_TOOLONG} line too long")

    def line(self, raw: bytes) -> None:
        parts = raw.decode("ascii", "replace").split()
        if not parts:
            return
        if not parts[0].isdigit() or not 0 < int(parts[0]) < 65536 or len(parts) < 2:
            self.emit(f"err 0 {ERR_SYNTAX} syntax")
            return
        seq, op, args = int(parts[0]), parts[1], parts[2:]
        if op != "M":  # the move waiting for its successor gets none: it stops
            self.flush()
            self._idle_until_arrival()
        handler = {"V": self._v, "?": self._status, "M": self._move, "H": self._hold,
                   "R": self._resume, "W": self._watchdog, "L": self._lift}.get(op)
        if handler is None:
            self.emit(f"err {seq} {ERR_UNKNOWN} unknown command")
            return
        try:
            handler(seq, args)
        except ValueError:
            self.emit(f"err {seq} {ERR_SYNTAX} bad number")

    def _v(self, seq: int, args: list[str]) -> None:
        self.emit(f"ok {seq} brushbot-braccio fw={FIRMWARE_VERSION} proto={PROTOCOL_VERSION}")

    def _status(self, seq: int, args: list[str]) -> None:
        state = "hold" if self.held else "idle"
        angles = " ".join(f"{int(a) // 100}.{int(a) % 100:02d}" for a in self.pos)
        self.emit(f"ok {seq} {state} {angles} {self.last_done}")

    def _hold(self, seq: int, args: list[str]) -> None:
        self.held = True
        self.emit(f"ok {seq}")

    def _resume(self, seq: int, args: list[str]) -> None:
        self.held = False
        self.emit(f"ok {seq}")

    def _watchdog(self, seq: int, args: list[str]) -> None:
        if len(args) != 1 or not args[0].isdigit():
            raise ValueError("W")
        ms = int(args[0])
        if ms != 0 and not 50 <= ms <= 60000:
            self.emit(f"err {seq} {ERR_RANGE} watchdog 0 or 50..60000 ms")
            return
        self.wd_ms = ms
        self.emit(f"ok {seq}")

    def _lift(self, seq: int, args: list[str]) -> None:
        if len(args) != 6:
            raise ValueError("L")
        v = np.array([_cdeg(a) for a in args], dtype=np.int64)
        if np.any(np.abs(v) > 9000):
            self.emit(f"err {seq} {ERR_RANGE} lift over 90 deg")
            return
        self.lift = v
        self.emit(f"ok {seq}")

    def _move(self, seq: int, args: list[str], fraction: float = 1.0) -> None:
        if len(args) not in (7, 8) or (len(args) == 8 and not args[7].isdigit()):
            raise ValueError("M")
        target = np.array([_cdeg(a) for a in args[:6]], dtype=np.int64)
        speed10 = _cdeg(args[6]) // 10  # tenths of °/s
        prev = int(args[7]) if len(args) == 8 else 0
        if self.pending is not None and seq == self.pending[0]:
            return  # a retransmission of the move still queued: its ok comes when it is done
        if seq == self.last_done or seq in self.recent:
            self._idle_until_arrival()
            self.emit(f"ok {seq}")  # a retransmission: done already, do not move again
            return
        self._accept(seq, target, speed10, prev, fraction)

    def _accept(self, seq: int, target: np.ndarray, speed10: int, prev: int, fraction: float) -> None:
        if prev and prev != self.last_accepted:
            self.emit(f"err {seq} {ERR_ORDER} out of order")
            return
        if self.held:
            self.emit(f"err {seq} {ERR_HELD} held")
            return
        for i, (lo, hi) in enumerate(LIMITS):
            if not lo * 100 <= target[i] <= hi * 100:
                self.emit(f"err {seq} {ERR_RANGE} joint {i} out of range")
                return
        if not 10 <= speed10 <= 3600:
            self.emit(f"err {seq} {ERR_RANGE} speed 1..360")
            return
        starts = [a for a, _ in self.spans] + ([self.pending[3]] if self.pending is not None else [])
        if self.arrival_s is not None and sum(a > self.arrival_s for a in starts) >= QUEUE:
            self.emit(f"err {seq} {ERR_BUSY} queue full")
            return
        self.last_accepted = seq
        speed = speed10 / 10.0
        if self.pending is not None:  # it gets a corner if this move was queued before it started
            queued = self.arrival_s is not None and self.arrival_s <= self.pending[3]
            self._finish(*self.pending[:3], nxt=(target, speed) if queued else None)
        if self.arrival_s is not None and (idle := self.arrived(self.arrival_s, self.skew)) > 0:
            self.skew += idle
            self.step = 0  # it stood still, waiting for this line
        if fraction < 1.0 or self.arrival_s is None:
            start = self.skew
            self._run(target, speed, fraction)
            self.spans = [*self.spans[-(2 * QUEUE):], (start, self.skew)]
            if fraction >= 1.0:
                self._done(seq)
            return
        self.pending = (seq, target, speed, self.skew)

    def flush(self) -> None:
        """Run the move waiting for its successor as one that stops at its end (none came in time)."""
        if self.pending is not None:
            self._finish(*self.pending[:3], nxt=None)

    def _finish(self, seq: int, target: np.ndarray, speed: float, nxt: tuple[np.ndarray, float] | None) -> None:
        self.pending = None
        start = self.skew
        self._run(target, speed, 1.0, nxt)
        self.spans = [*self.spans[-(2 * QUEUE):], (start, self.skew)]
        self._done(seq)

    def _done(self, seq: int) -> None:
        self.last_done = seq
        self.recent = [*self.recent[-(RECENT - 1):], seq]
        self.last_activity = self.now()
        self.emit(f"ok {seq}")

    def _idle_until_arrival(self) -> None:
        """A line that queues nothing: an idle board has waited for it."""
        if self.pending is None and self.arrival_s is not None and self.arrival_s > self.skew:
            self.step = 0
            self.skew = self.arrival_s

    def _clamp(self, cdeg: np.ndarray) -> np.ndarray:
        lo = np.array([a for a, _ in LIMITS]) * 100
        hi = np.array([b for _, b in LIMITS]) * 100
        return np.clip(cdeg, lo, hi).astype(np.int64)

    def _run(self, target: np.ndarray, speed: float, fraction: float = 1.0,
             nxt: tuple[np.ndarray, float] | None = None) -> None:
        """Sweep the world through a move's frames (ramped as motion.c ramps them) and spend them."""
        leave = servo.exit_step(self.pos, target, speed, *nxt) if nxt is not None else 0
        frames, self.step = servo.profile(self.pos, target, speed, self.step, leave)
        n = len(frames) - 1
        last = max(1, int(n * fraction)) if fraction < 1.0 else n
        frames = frames[: last + 1]
        self.world.sweep(frames, complete=fraction >= 1.0)
        self.pos = frames[-1]
        self.skew += last * servo.FRAME_S
