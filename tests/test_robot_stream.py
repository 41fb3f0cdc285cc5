"""Streaming motion on the simulator, whose wire runs in virtual time: every move — travel, dips
and cleans too — reaches the board while it still runs the one before, and the ETA matches the
board's clock. A host that keeps one move on the board (QUEUE = 1) idles a round trip per move and
fails both."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from brushbot.core import strokes_file
from brushbot.robot.compiler import CompileOptions
from brushbot.robot.job import connect, prepare
from brushbot.robot.runner import Runner
from brushbot.robot.sim import protocol_sim
from brushbot.robot.sim.human import SimulatedHuman
from brushbot.robot.sim.world import World
from test_robot_sim import example


def test_every_move_streams_and_the_eta_matches_the_board(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("BRUSHBOT_STATE_DIR", str(tmp_path / "state"))
    monkeypatch.setenv("BRUSHBOT_CONFIG_DIR", str(tmp_path / "config"))
    strokes = tmp_path / "strokes.json"
    strokes_file.save(example(), strokes)
    job = prepare(strokes, None, "sim://stream", CompileOptions(), journal_path=os.devnull)
    protocol_sim.register("stream", World(), reset_on_open=False)
    link = connect("sim://stream")
    entry = protocol_sim.entry("stream")
    t0, clock = entry["fw"].skew, entry["link"]
    clock.queued = clock.idle = 0
    try:
        human = SimulatedHuman(link.ser)
        Runner(job.plan, job.painting, job.cal, job.opts, link, job.journal, human, job.est.step_s).run()
    finally:
        link.ser.close()
        protocol_sim.forget("stream")
    moves = sum(s.kind != "prompt" for s in job.plan.steps)
    assert clock.queued + clock.idle == moves
    assert clock.queued_share >= 0.9, clock.queued_share
    board = entry["fw"].skew - t0
    assert abs(job.est.total_s - board) <= 0.05 * board, (job.est.total_s, board)
