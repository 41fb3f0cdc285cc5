"""The real firmware ELF, built with avr-gcc and run in simavr through a small harness.

Skipped cleanly where avr-gcc, simavr or its headers are missing. Every read has a deadline, so a
hung simulation fails the test instead of hanging the suite.
"""

from __future__ import annotations

import os
import selectors
import shutil
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from brushbot.robot import protocol as P
from brushbot.robot import servo

FW = Path(__file__).resolve().parents[1] / "src" / "brushbot" / "robot" / "firmware"
#: One pytest-xdist worker runs these tests, in order: they build into the one firmware/build folder,
#: and the later ones talk to the board the banner test has seen boot (the module's fixture).
pytestmark = pytest.mark.xdist_group("firmware-build")


def _build() -> Path:
    if not shutil.which("avr-gcc") or not shutil.which("make"):
        pytest.skip("avr-gcc not installed (apt-get install gcc-avr avr-libc)")
    if not Path("/usr/include/simavr/sim_avr.h").exists():
        pytest.skip("simavr headers not installed (apt-get install simavr libsimavr-dev)")
    r = subprocess.run(["make", "-s", "-C", str(FW), "all", "harness"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return FW / "build"


class Board:
    def __init__(self, build: Path) -> None:
        self.p = subprocess.Popen([str(build / "harness"), str(build / "brushbot-braccio.elf")],
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        self.sel = selectors.DefaultSelector()
        self.sel.register(self.p.stdout, selectors.EVENT_READ)  # type: ignore[arg-type]
        self.buf = b""

    def line(self, timeout: float = 10.0) -> str:
        deadline = time.monotonic() + timeout
        while b"\n" not in self.buf:
            left = deadline - time.monotonic()
            if left <= 0 or not self.sel.select(left):
                raise AssertionError(f"no line from the firmware within {timeout} s")
            chunk = os.read(self.p.stdout.fileno(), 4096)  # type: ignore[union-attr]
            if not chunk:
                raise AssertionError("harness exited")
            self.buf += chunk
        line, self.buf = self.buf.split(b"\n", 1)
        return line.decode()

    def send(self, text: str) -> None:
        self.p.stdin.write(text.encode() + b"\n")  # type: ignore[union-attr]
        self.p.stdin.flush()  # type: ignore[union-attr]

    def ask(self, text: str) -> str:
        self.send(text)
        return self.line()

    def banner(self) -> P.Banner:
        while True:  # after 6 s of soft start in simulated time (slower than real time on a busy host)
            msg = P.decode(self.line(timeout=120.0).encode())
            if isinstance(msg, P.Banner):
                return msg

    def close(self) -> None:
        self.p.kill()
        self.p.wait()


@pytest.fixture(scope="module")
def board() -> Iterator[Board]:
    b = Board(_build())
    yield b
    b.close()


def test_firmware_size_fits_an_uno() -> None:
    build = _build()
    r = subprocess.run(["avr-size", str(build / "brushbot-braccio.elf")], capture_output=True, text=True)
    text, data, bss = (int(v) for v in r.stdout.splitlines()[1].split()[:3])
    assert text + data < 32256 - 512  # flash minus the Optiboot bootloader
    assert data + bss < 2048 - 256  # SRAM, leaving room for the stack


def test_boot_banner_soft_start_version_and_status(board: Board) -> None:
    b = board.banner()
    assert b.protocol == P.PROTOCOL_VERSION
    level, edges = board.ask("!pin12").split()[1:]
    assert level == "1" and int(edges) > 100  # pin 12 was pulsed, then left high
    # As gentle as the official Braccio library: 80/450 us until 2 s, 75/430 us until 6 s.
    end_us, n1, high1, low1, n2, high2, low2 = (float(v) for v in board.ask("!soft").split()[1:])
    assert 5.9e6 <= end_us <= 6.1e6
    assert n1 > 3000 and abs(high1 - 80) <= 4 and abs(low1 - 450) <= 12
    assert n2 > 6000 and abs(high2 - 75) <= 4 and abs(low2 - 430) <= 12
    assert board.ask("1 V") == f"ok 1 brushbot-braccio fw={b.firmware} proto={P.PROTOCOL_VERSION}"
    st = P.parse_status(P.decode(board.ask("2 ?").encode()))  # type: ignore[arg-type]
    assert st.state == "idle" and st.last == 0
    assert st.angles == tuple(c / 100 for c in servo.BOOT_CDEG)


def test_moves_pulses_dedup_and_errors(board: Board) -> None:
    target = [1000, 2000, 6000, 12000, 17000, 7300]
    line = P.encode_move(10, [c / 100 for c in target], 300.0).decode().strip()
    assert board.ask(line) == "ok 10"
    assert board.ask(line) == "ok 10"  # retransmission: acknowledged, not repeated
    other = P.encode_move(10, [90, 90, 90, 90, 90, 73], 300.0).decode().strip()
    assert board.ask(other) == "ok 10"  # the number decides: a finished move never runs again
    time.sleep(0.3)  # let a few 20 ms frames pass so the pins carry the new widths
    widths = [int(v) for v in board.ask("!pulses").split()[1:]]
    expected = servo.cdeg_to_ticks(target).tolist()
    assert all(abs(w - e) <= 1 for w, e in zip(widths, expected, strict=True)), (widths, expected)
    st = P.parse_status(P.decode(board.ask("11 ?").encode()))  # type: ignore[arg-type]
    assert st.last == 10 and st.angles == tuple(c / 100 for c in target)
    assert board.ask("12 M 90 5 60 60 90 73 100").startswith(f"err 12 {P.ERR_RANGE} ")
    assert board.ask("13 M 90 60 60 60 90 73 0.5").startswith(f"err 13 {P.ERR_RANGE} ")
    assert board.ask("14 M 90 60 6x 60 90 73 100").startswith(f"err 14 {P.ERR_SYNTAX} ")
    assert board.ask("15 Z").startswith(f"err 15 {P.ERR_UNKNOWN} ")
    assert board.ask("hello").startswith(f"err 0 {P.ERR_SYNTAX} ")
    assert board.ask("16 " + "9" * 120).startswith(f"err 0 {P.ERR_TOOLONG} ")


def test_synchronised_move_takes_the_expected_frames(board: Board) -> None:
    start = P.parse_status(P.decode(board.ask("20 ?").encode()))  # type: ignore[arg-type]
    board.send("21 M 90 90 90 90 90 73 60")
    seen = []
    while True:
        board.send("22 ?")
        msg = P.decode(board.line().encode())
        if isinstance(msg, P.Reply) and msg.seq == 21:
            assert board.line().startswith("ok 22 idle")  # the status asked just before
            break
        seen.append(P.parse_status(msg))  # type: ignore[arg-type]
        time.sleep(0.02)
    moving = [s for s in seen if s.state == "move"]
    assert moving, "status answers while the arm moves"
    # all joints advance together: at every sample each joint is the same fraction of the way
    a0 = [c / 100 for c in (int(round(v * 100)) for v in start.angles)]
    for s in moving:
        fr = [(s.angles[i] - a0[i]) / (90 - a0[i]) for i in range(5) if abs(90 - a0[i]) > 20]
        assert max(fr) - min(fr) < 0.03


def test_watchdog_lifts_and_holds_until_resumed(board: Board) -> None:
    assert board.ask("30 M 90 60 60 60 90 73 300") == "ok 30"
    assert board.ask("31 L 0 10 0 0 0 0") == "ok 31"
    assert board.ask("32 W 100") == "ok 32"
    assert board.line().startswith("# watchdog")
    # The lift is a real move in the simulated AVR, whose speed depends on the host's load: wait for
    # it to finish (bounded), then check it is not lifted again.
    deadline = time.monotonic() + 10.0
    while True:
        st = P.parse_status(P.decode(board.ask("33 ?").encode()))  # type: ignore[arg-type]
        if st.angles[1] == 70.0 or time.monotonic() > deadline:
            break
        time.sleep(0.1)
    assert st.state == "hold" and st.angles[1] == 70.0
    time.sleep(0.3)
    st = P.parse_status(P.decode(board.ask("33 ?").encode()))  # type: ignore[arg-type]
    assert st.state == "hold" and st.angles[1] == 70.0  # lifted once, not again
    assert board.ask("34 M 90 60 60 60 90 73 300") == f"err 34 {P.ERR_HELD} held"
    assert board.ask("35 W 0") == "ok 35"
    assert board.ask("36 R") == "ok 36"
    assert board.ask("37 M 90 60 60 60 90 73 300") == "ok 37"


def test_queued_moves_ramp_and_flow_as_the_simulator_moves_them(board: Board) -> None:
    """Moves sent at once behind a running one: each starts in the frame after the previous one
    ends, so their acknowledgements are exactly their own durations apart, and those durations
    are servo.profile's: up from rest by at most ACCEL a frame, through the corners into moves
    going the same way at full speed, down to a stop at the last (without ramps: 10, 10, 5 frames)."""
    st = P.parse_status(P.decode(board.ask("40 ?").encode()))  # type: ignore[arg-type]
    a = list(st.angles)
    a[2] = round(a[2] + (10.0 if a[2] < 90 else -10.0), 2)
    lines = [P.encode_move(40, a, 30.0).decode().strip(),  # runs while the others arrive
             P.encode_move(41, a, 30.0).decode().strip()]  # stays put: the next starts from rest
    poses, b = [], list(a)
    for seq, step in ((42, 6.0), (43, 6.0), (44, 3.0)):  # 30 °/s: 0.6° a frame at full speed
        b[1] = round(b[1] + step, 2)
        lines.append(P.encode_move(seq, b, 30.0).decode().strip())
        poses.append(np.round(np.array(b) * 100).astype(np.int64))
    board.send("!stamps")
    board.send("\n".join(lines))
    got = [board.line().split() for _ in range(5)]
    board.send("!stamps")
    assert [g[1:] for g in got] == [["ok", str(s)] for s in range(40, 45)]
    t = [int(g[0][1:]) for g in got]
    frames, prev, step = [], np.round(np.array(a) * 100).astype(np.int64), 0
    for k, pose in enumerate(poses):
        leave = servo.exit_step(prev, pose, 30.0, poses[k + 1], 30.0) if k + 1 < len(poses) else 0
        moved, step = servo.profile(prev, pose, 30.0, step, leave)
        frames.append(len(moved) - 1)
        prev = pose
    assert frames != [10, 10, 5]
    for k in (2, 3, 4):  # a dwell would add a whole 20 ms frame; frames run 11 us long (the ISR's edges)
        assert abs((t[k] - t[k - 1]) - frames[k - 2] * 20000) <= 1000, (t, frames)
    # a move queued behind one the board never got is refused, so a lost line cannot reorder moves
    assert board.ask(P.encode_move(46, b, 30.0, prev=45).decode().strip()) == f"err 46 {P.ERR_ORDER} out of order"
    assert board.ask(P.encode_move(47, b, 30.0, prev=44).decode().strip()) == "ok 47"


def test_reset_sends_the_banner_again(board: Board) -> None:
    board.send("!reset")
    assert board.banner().protocol == P.PROTOCOL_VERSION
    st = P.parse_status(P.decode(board.ask("1 ?").encode()))  # type: ignore[arg-type]
    assert st.last == 0
