"""A real arm, only when its port is named: BRUSHBOT_ROBOT_PORT=/dev/ttyACM0 pytest -k hardware.

Moves nothing: it checks the handshake, the status query and that a retransmitted command is
acknowledged without motion (the arm is commanded to where it already is).
"""

from __future__ import annotations

import os

import pytest

from brushbot.robot.job import connect

PORT = os.environ.get("BRUSHBOT_ROBOT_PORT")


@pytest.mark.skipif(not PORT, reason="no real arm: set BRUSHBOT_ROBOT_PORT to test one")
def test_hardware_handshake_and_status() -> None:
    link = connect(PORT)  # type: ignore[arg-type]
    try:
        st = link.status()
        assert st.state in ("idle", "hold")
        if st.state == "hold":
            assert link.command("R").ok
        assert link.move(st.angles, 10.0, 0.5).ok
        assert link.status().angles == st.angles
    finally:
        link.ser.close()
