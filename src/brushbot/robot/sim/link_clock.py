"""The serial wire in the simulator's virtual time, so a host that waits for every reply is slower.

The simulated board runs a move to its end the moment its line arrives, so its clock (the
firmware's ``skew``: seconds of motion) is always at the end of the last move received. The
host's clock is what it last heard: a reply emitted at board time ``t`` is heard at ``t`` plus its
time on the wire. A line the host sends then reaches the board a wire time later; if the board
has already finished every move by then it idles until the line arrives (stop-and-go costs a
round trip per move), otherwise the move waits in the queue and follows without a gap. The
counts of moves that arrived queued or idle are what tests and benchmarks check.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

from brushbot.robot.link_timing import LinkTiming


@dataclass
class LinkClock:
    timing: LinkTiming = field(default_factory=LinkTiming)
    host_s: float = 0.0  #: board time at which the host last heard something
    wire_free_s: float = 0.0  #: board time the host's outgoing wire is free again
    queued: int = 0  #: moves that arrived while the board was still busy
    idle: int = 0  #: moves that arrived at an idle board
    idle_s: float = 0.0  #: board time spent waiting for lines
    #: Replies in the output buffer: (stream offset of their end, board time emitted, bytes).
    _stamps: deque[tuple[int, float, int]] = field(default_factory=deque)
    _produced: int = 0
    _consumed: int = 0

    def emitted(self, n_bytes: int, board_s: float) -> None:
        self._produced += n_bytes
        self._stamps.append((self._produced, board_s, n_bytes))

    def heard_by_now(self, buffered: int) -> int:
        """How many bytes at the head of the input buffer have reached the host by its clock; at
        least the first line (a host reading then waits for it). The board runs queued moves to
        their end at once, so their replies sit in the buffer before the host could hear them."""
        if not self._stamps:
            return buffered
        end = self._stamps[0][0]
        for cum_end, t, n in self._stamps:
            if t + self.timing.line_s(n) > self.host_s:
                break
            end = cum_end
        return min(buffered, end - self._consumed)

    def read(self, n_bytes: int, board_s: float) -> None:
        """The host took ``n_bytes`` from the input buffer: it has heard every line they end; a
        read that found nothing was a wait, which outlasts whatever the board was doing."""
        if not n_bytes:
            self.host_s = max(self.host_s, board_s)
        self._consumed += n_bytes
        while self._stamps and self._stamps[0][0] <= self._consumed:
            _, t, n = self._stamps.popleft()
            self.host_s = max(self.host_s, t + self.timing.line_s(n))

    def dropped(self) -> None:
        """The input buffer was cleared (reset_input_buffer, a pulled cable)."""
        self._stamps.clear()
        self._consumed = self._produced

    def arrival(self, n_bytes: int) -> float:
        """Board time at which a line the host writes now has fully arrived."""
        start = max(self.host_s, self.wire_free_s)
        self.wire_free_s = start + n_bytes * 10.0 / self.timing.baud
        return self.wire_free_s + self.timing.usb_s

    def move_arrived(self, arrival_s: float, board_s: float) -> float:
        """Count a move line; returns how long the board idled waiting for it."""
        if arrival_s > board_s:
            self.idle += 1
            self.idle_s += arrival_s - board_s
            return arrival_s - board_s
        self.queued += 1
        return 0.0

    @property
    def queued_share(self) -> float:
        n = self.queued + self.idle
        return self.queued / n if n else 0.0
