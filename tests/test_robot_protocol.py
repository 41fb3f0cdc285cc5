"""Protocol encode/decode and the firmware model's replies (dedup, hold, ranges, garbage)."""

from __future__ import annotations

import numpy as np

from brushbot.robot import protocol as P
from brushbot.robot import servo
from brushbot.robot.sim.device import Firmware, _cdeg
from brushbot.robot.sim.world import World


def test_encode_move_and_decode_replies() -> None:
    line = P.encode_move(7, [90, 45.125, 180, 0, 90, 73], 30)
    assert line == b"7 M 90.00 45.12 180.00 0.00 90.00 73.00 30.0\n"
    assert P.decode(b"ok 7") == P.Reply(True, 7)
    assert P.decode(b"err 9 3 joint out of range") == P.Reply(False, 9, 3, "joint out of range")
    assert P.decode(b"brushbot-braccio fw=1.0.0 proto=1") == P.Banner("1.0.0", 1)
    for junk in (b"", b"# note", b"\xff\xfeok", b"ok", b"ok x", b"err 1", b"hello"):
        assert P.decode(junk) is None
    st = P.parse_status(P.Reply(True, 3, fields=("idle", "90.00", "45.00", "1", "2", "3", "4", "12")))
    assert st.state == "idle" and st.angles[1] == 45.0 and st.last == 12


def test_sequence_numbers_wrap_without_zero() -> None:
    assert P.next_seq(1) == 2
    assert P.next_seq(65535) == 1
    assert P.next_seq(0) == 1


def test_cdeg_parser_matches_firmware_rules() -> None:
    assert _cdeg("90") == 9000 and _cdeg("45.5") == 4550 and _cdeg("-3.25") == -325
    for bad in ("", "1.234", "abc", "1e3", "123456"):
        try:
            _cdeg(bad)
        except ValueError:
            continue
        raise AssertionError(bad)


def _fw() -> tuple[Firmware, list[str]]:
    out: list[str] = []
    fw = Firmware(World(), out.append)
    return fw, out


def test_firmware_model_banner_moves_dedup_and_errors() -> None:
    fw, out = _fw()
    assert out.pop(0).startswith("brushbot-braccio fw=")
    fw.receive(b"1 M 90 60 60 60 90 73 100\n")
    assert out.pop() == "ok 1"
    pos = fw.pos.copy()
    fw.receive(b"1 M 90 80 80 80 90 73 100\n")  # retransmitted number: acknowledged, not moved
    assert out.pop() == "ok 1" and np.array_equal(fw.pos, pos)
    fw.receive(b"2 M 90 5 60 60 90 73 100\n")
    assert out.pop().startswith("err 2 3")
    fw.receive(b"3 M 90 60 60 60 90 73 0.5\n")
    assert out.pop().startswith("err 3 3")
    fw.receive(b"4 Z\n")
    assert out.pop().startswith("err 4 2")
    fw.receive(b"x y\n")
    assert out.pop().startswith("err 0 1")
    fw.receive(b"5 H\n6 M 90 61 60 60 90 73 100\n7 R\n8 ?\n")
    assert out[-4:-1] == ["ok 5", "err 6 4 held", "ok 7"]
    assert out[-1] == "ok 8 idle 90.00 60.00 60.00 60.00 90.00 73.00 1"


def test_moves_ramp_by_the_acceleration_limit_and_arrive_together() -> None:
    # 30 degrees at 30 deg/s: 60 cdeg per 20 ms frame would be 50 frames; ramps of 24 cdeg per
    # frame per frame up from rest and down to a stop add 2
    start, end = np.array([9000] * 6), np.array([9000, 6000, 9000, 9000, 8000, 9000])
    frames, last = servo.profile(start, end, 30.0)
    steps = np.abs(np.diff(frames[:, 1]))
    assert len(frames) - 1 == 52 and steps.max() == 60
    assert np.abs(np.diff(np.concatenate([[0], steps, [0]]))).max() <= servo.ACCEL  # from rest, to rest
    assert np.array_equal(frames[-1], end) and last == steps[-1]
    done = (frames[:, 1] - 9000) / -3000
    assert np.abs((frames[:, 4] - 9000) / -1000 - done).max() < 0.001  # every joint the same way along
    # a move queued behind one going the same way keeps its speed; a corner slows it
    ahead, across = end.copy(), end.copy()
    ahead[1], across[2] = 3000, 6000
    assert servo.exit_step(start, end, 30.0, ahead, 30.0) == 60
    assert servo.exit_step(start, end, 30.0, across, 30.0) == servo.ACCEL
    assert len(servo.profile(start, end, 30.0, 0, 60)[0]) - 1 == 51  # no ramp down at the end


def test_watchdog_lifts_once_and_holds() -> None:
    t = [0.0]
    out: list[str] = []
    fw = Firmware(World(), out.append, clock=lambda: t[0])
    fw.receive(b"1 W 100\n2 L 0 10 0 0 0 0\n3 M 90 60 60 60 90 73 100\n")
    t[0] += 0.5
    fw.tick()
    fw.tick()
    assert fw.held and fw.pos[1] == 7000  # lifted once by +10 degrees on the shoulder
    fw.receive(b"4 M 90 60 60 60 90 73 100\n")
    assert out[-1] == "err 4 4 held"
    fw.receive(b"5 R\n6 M 90 60 60 60 90 73 100\n")
    assert out[-2:] == ["ok 5", "ok 6"] and fw.pos[1] == 6000
