"""Talking to the firmware reliably: sequence numbers, timeouts, retransmission, reset detection.

Read timeouts return short data (they do not raise), so every wait runs against a deadline; a
vanished port raises SerialException, which becomes :class:`LinkLost`. A boot banner arriving
while a reply is awaited means the board reset: :class:`BoardReset`.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import serial

from brushbot.robot import protocol as P
from brushbot.robot.errors import BoardReset, DeviceError, LinkLost

#: Extra seconds allowed beyond the move's expected duration before a command is sent again.
ACK_MARGIN_S = 1.5
RETRIES = 6
#: An Uno resets when the port opens: bootloader (~0.5 s) + the 6 s soft start, then the banner.
BOOT_TIMEOUT_S = 9.0
#: Host-side speed caps (°/s of the joint that moves most): no move is faster than MAX_DEG_S, and
#: the first move after connecting, from a pose the host did not choose, is made at FIRST_DEG_S.
MAX_DEG_S = 120.0
FIRST_DEG_S = 20.0


class Link:
    def __init__(self, ser: serial.SerialBase, *, margin_s: float = ACK_MARGIN_S,
                 retries: int = RETRIES, log: Callable[[str], None] | None = None) -> None:
        self.ser = ser
        self.port = getattr(ser, "port", "?")
        #: 0 for the simulator (moves take no wall time), 1 for a real arm.
        self.time_scale = float(getattr(ser, "time_scale", 1.0))
        self.margin_s = margin_s
        self.retries = retries
        self.seq = 0
        self.log = log
        self._buf = b""
        self.banner: P.Banner | None = None
        self.boot_status: P.Status | None = None
        self.retransmits = 0
        self.garbage = 0
        self.moves = 0  # moves sent since connecting (the first one is made slowly)
        self._outstanding: dict[int, tuple[bytes, float]] = {}  # seq → (line, seconds it runs)
        self._early: dict[int, P.Reply] = {}  # replies that came before the one awaited

    # --- low level -----------------------------------------------------------------------------
    def _read_line(self, deadline: float) -> bytes | None:
        while True:
            if b"\n" in self._buf:
                line, self._buf = self._buf.split(b"\n", 1)
                return line
            if time.monotonic() >= deadline:
                return None
            try:
                chunk = self.ser.read(max(1, self.ser.in_waiting))
            except (serial.SerialException, OSError) as exc:
                raise LinkLost(f"lost the connection to {self.port} ({exc})") from None
            self._buf += chunk
            if len(self._buf) > 4 * P.MAX_LINE and b"\n" not in self._buf:
                self._buf = b""  # line noise without end

    def _write(self, data: bytes) -> None:
        if self.log:
            self.log(f"> {data.decode().strip()}")
        try:
            self.ser.write(data)
        except (serial.SerialException, OSError) as exc:
            raise LinkLost(f"lost the connection to {self.port} ({exc})") from None

    # --- handshake --------------------------------------------------------------------------------
    def handshake(self, boot_timeout_s: float = BOOT_TIMEOUT_S) -> P.Status:
        """Wait for the boot banner (an Uno resets on open: bootloader + soft start ≈ 6.5 s), else
        ask; check the protocol."""
        deadline = time.monotonic() + (boot_timeout_s * self.time_scale if self.time_scale else 0.5)
        heard: list[bytes] = []
        while (line := self._read_line(deadline)) is not None:
            msg = P.decode(line)
            if isinstance(msg, P.Banner):
                self.banner = msg
                break
            heard.append(line)
        if self.banner is None:  # no reset on open (or banner lost): ask
            try:
                reply = self.command("V", timeout_s=min(1.0, boot_timeout_s / 3) * (self.time_scale or 0.2),
                                     retries=2)
                self.banner = P.parse_version(reply)
            except DeviceError:
                got = b" ".join(heard)[:40].decode("ascii", "replace")
                raise DeviceError(
                    f"no handshake from {self.port}: is the brushbot firmware flashed "
                    f"(brushbot robot flash --port {self.port})?" + (f" (heard {got!r})" if got else "")
                ) from None
        if self.banner.protocol != P.PROTOCOL_VERSION:
            raise DeviceError(
                f"wrong firmware on {self.port}: it speaks protocol {self.banner.protocol} "
                f"(firmware {self.banner.firmware}), this brushbot needs protocol {P.PROTOCOL_VERSION}: "
                f"reflash with brushbot robot flash --port {self.port}"
            )
        st = self.boot_status = self.status()
        self.seq = max(self.seq, st.last)  # never reuse the number of the last completed move
        return st

    # --- commands ---------------------------------------------------------------------------------
    def command(self, op: str, *args: float | int, timeout_s: float | None = None,
                retries: int | None = None, raw: bytes | None = None) -> P.Reply:
        """Send one command and return its reply; resend the same line on silence."""
        self.seq = P.next_seq(self.seq)
        seq = self.seq
        line = f"{seq} ".encode() + raw if raw is not None else P.encode(seq, op, *args)
        wait = timeout_s if timeout_s is not None else self.margin_s
        for attempt in range((retries if retries is not None else self.retries) + 1):
            if attempt:
                self.retransmits += 1
            self._write(line)
            deadline = time.monotonic() + wait
            while (got := self._read_line(deadline)) is not None:
                msg = self._decode(got)
                if msg is None:
                    continue
                if msg.seq == seq:
                    return msg
                if msg.seq in self._outstanding and msg.ok:  # a queued move finished meanwhile
                    self._early[msg.seq] = msg
        raise LinkLost(f"no reply from the arm on {self.port} after {self.retries + 1} tries")

    def move(self, angles: tuple[float, ...] | list[float], speed: float, expected_s: float) -> P.Reply:
        """One synchronised move, acknowledged once done; speed capped on the host side."""
        return self.await_move(self.send_move(angles, speed, expected_s))

    def send_move(self, angles: tuple[float, ...] | list[float], speed: float, expected_s: float) -> int:
        """Queue a move on the board without waiting (it runs after those sent before it); its
        reply is collected by :meth:`await_move`. Returns its sequence number."""
        cap = FIRST_DEG_S if self.moves == 0 else MAX_DEG_S
        if speed > cap:
            expected_s *= speed / cap
            speed = cap
        self.moves += 1
        prev = next(reversed(self._outstanding), 0)  # queued behind that one, and only behind it
        self.seq = P.next_seq(self.seq)
        line = P.encode_move(self.seq, angles, speed, prev)
        self._outstanding[self.seq] = (line, expected_s * self.time_scale)
        self._write(line)
        return self.seq

    def await_move(self, seq: int) -> P.Reply:
        """The reply to a sent move: moves finish in order, so the wait allows for those queued
        before it; on silence every unanswered move is sent again (the firmware acknowledges a
        finished one again instead of repeating it)."""
        for attempt in range(self.retries + 1):
            if seq in self._early:
                return self._take(seq, self._early.pop(seq))
            if attempt:
                self.retransmits += 1
                for line, _ in self._outstanding.values():
                    self._write(line)
            wait = 0.0
            for s_, (_, t) in self._outstanding.items():  # in the order sent
                wait += t
                if s_ == seq:
                    break
            deadline = time.monotonic() + wait + self.margin_s
            while (got := self._read_line(deadline)) is not None:
                msg = self._decode(got)
                if msg is None:
                    continue
                if msg.seq == seq:
                    if not msg.ok and msg.code == P.ERR_ORDER:
                        break  # the move it follows was lost on the way: send them again
                    return self._take(seq, msg)
                if msg.seq in self._outstanding and msg.ok:  # (refusals are answered again on resending)
                    self._early[msg.seq] = msg
        raise LinkLost(f"no reply from the arm on {self.port} after {self.retries + 1} tries")

    def _take(self, seq: int, reply: P.Reply) -> P.Reply:
        self._outstanding.pop(seq, None)
        if not reply.ok:  # the board refused it (held): those queued behind it come back refused too
            self.drop_outstanding()
        return reply

    def drop_outstanding(self) -> None:
        self._outstanding.clear()
        self._early.clear()

    def _decode(self, got: bytes) -> P.Reply | None:
        msg = P.decode(got)
        if self.log:
            self.log(f"< {got.decode('ascii', 'replace').strip()}")
        if isinstance(msg, P.Banner):
            self.banner = msg
            raise BoardReset(f"the arm on {self.port} reset mid-command")
        if msg is None:
            self.garbage += bool(got.strip()) and not got.startswith(b"#")
        return msg

    def status(self) -> P.Status:
        return P.parse_status(self.command("?"))

    def setup(self, watchdog_ms: int, lift: tuple[float, ...]) -> None:
        for op, args in (("W", (int(watchdog_ms),)), ("L", tuple(float(v) for v in lift))):
            r = self.command(op, *args)
            if not r.ok:
                raise DeviceError(f"the arm refused {op}: {r.text}")
