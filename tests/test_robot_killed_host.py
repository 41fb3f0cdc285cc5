"""A host killed with ``kill -9`` mid-job, then ``brushbot robot resume``: the simulated arm runs in
its own process (``brushbot.robot.sim.server``), as a real arm outlives the host, and records what
it painted. Every planned segment must be painted exactly once, in its stroke's colour (a board
that resets when the port opens cannot tell which of the moves queued on it finished: those, at
most QUEUE segments of one stroke, may be retraced)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from brushbot.core import strokes_file
from brushbot.robot.job import reopen
from brushbot.robot.protocol import QUEUE
from brushbot.robot.sim.world import PaintMove, World
from test_robot_sim import _app, example, paint_counts

HOST = "import sys; from brushbot.cli.app import main; sys.argv = ['brushbot', *sys.argv[1:]]; main()"


def _server(record: Path, query: str) -> tuple[subprocess.Popen, str]:
    p = subprocess.Popen([sys.executable, "-m", "brushbot.robot.sim.server", "--record", str(record),
                          "--query", query], stdout=subprocess.PIPE, text=True)
    line = p.stdout.readline()  # type: ignore[union-attr]
    assert line.startswith("listening "), line
    return p, "simnet://" + line.split()[1]


def _wait_for(p: subprocess.Popen, prefix: str, at_least: int, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = p.stdout.readline()  # type: ignore[union-attr]
        if line.startswith(prefix) and int(line.split()[1]) >= at_least:
            return
    raise AssertionError(f"the simulated arm never reported {prefix} {at_least}")


@pytest.mark.slow
@pytest.mark.parametrize("reset_on_open", [0, 1], ids=["board-keeps-running", "board-resets"])
def test_kill_9_mid_job_then_resume_paints_every_segment_once(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, reset_on_open: int) -> None:
    env = {**os.environ, "BRUSHBOT_STATE_DIR": str(tmp_path / "state"),
           "BRUSHBOT_CONFIG_DIR": str(tmp_path / "config"), "OMP_NUM_THREADS": "1"}
    for k in ("BRUSHBOT_STATE_DIR", "BRUSHBOT_CONFIG_DIR"):
        monkeypatch.setenv(k, env[k])
    strokes = tmp_path / "strokes.json"
    strokes_file.save(example(), strokes)
    record = tmp_path / "moves.json"
    server, url = _server(record, f"reset_on_open={reset_on_open}")
    try:
        host = subprocess.Popen([sys.executable, "-c", HOST, "robot", "run", str(strokes), "--port", url],
                                stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, env=env)
        host.stdin.write(b"\n" * 20)  # type: ignore[union-attr]
        host.stdin.flush()  # type: ignore[union-attr]
        _wait_for(server, "moves", 700)
        os.kill(host.pid, signal.SIGKILL)
        host.wait()
        _wait_for(server, "closed", 1)
        assert reopen().journal.state == "running"  # nobody got to record anything
        r = CliRunner().invoke(_app(), ["robot", "resume", "--port", url], input="\n" * 20)
        assert r.exit_code == 0, r.output
        _wait_for(server, "closed", 2)
    finally:
        server.kill()
        server.wait()
    doc = json.loads(record.read_text())
    world = World()  # the server's default setup: same sheet, so the same canvas mapping
    world.moves = [PaintMove(np.array(m["start"]), np.array(m["end"]), m["complete"], m["color"] is not None,
                             m["color"]) for m in doc["moves"]]
    job = reopen()
    assert job.journal.state == "done"
    counts = paint_counts(world, job)
    assert counts.min() == 1, "a planned segment was never painted"
    # a reset board cannot tell which of the moves queued on it finished: those few are retraced
    assert counts.max() == 1 if not reset_on_open else (counts > 1).sum() <= QUEUE
    assert doc["events"]["dry_mm"] == 0 and doc["events"]["smears"] == 0


def test_moves_logged_after_the_last_save_survive_a_kill(tmp_path: Path) -> None:
    """What the arm confirmed between two saves is in the progress log, so a host killed there
    resumes after it (and asks the board about the move still in flight), not from the last save."""
    from brushbot.robot.journal import Journal

    j = Journal(strokes_path="strokes.json", strokes_sha256="s", calibration_path=None, calibration_sha256="c",
                port="sim://", options={}, total_steps=10, path=str(tmp_path / "robot-job.json"))
    j.save()
    j.log_send(0, 1)
    j.log_ack(0)
    j.log_send(1, 2)
    j.log_send(2, 3)
    j.log_ack(1)  # then kill -9: no save
    back = Journal.load(tmp_path / "robot-job.json")
    assert back.done == 2
    assert back.inflight == [{"seq": 3, "step": 2}]
    back.save()  # a save holds everything logged, and the log starts over
    assert Journal.load(tmp_path / "robot-job.json").done == 2
    assert Path(back.log_path).read_text() == ""
