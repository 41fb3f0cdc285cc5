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
from brushbot.robot.job import prepare
from brushbot.robot.sim.clocked_run import clocked_run
from test_robot_sim import example


def _run_on_sim(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, strokes: int = 36, **runner) -> tuple:
    """(plan, ETA s, the wire's clock, the board's seconds) of one run of the example."""
    monkeypatch.setenv("BRUSHBOT_STATE_DIR", str(tmp_path / "state"))
    monkeypatch.setenv("BRUSHBOT_CONFIG_DIR", str(tmp_path / "config"))
    path = tmp_path / "strokes.json"
    strokes_file.save(example(strokes), path)
    job = prepare(path, None, "sim://stream", CompileOptions(), journal_path=os.devnull)
    clock, board = clocked_run(job, "stream", **runner)
    return job.plan, job.est.total_s, clock, board


def test_every_move_streams_and_the_eta_matches_the_board(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    plan, eta, clock, board = _run_on_sim(tmp_path, monkeypatch)
    moves = sum(s.kind != "prompt" for s in plan.steps)
    assert clock.queued + clock.idle == moves
    assert clock.queued_share >= 0.9, clock.queued_share
    assert abs(eta - board) <= 0.05 * board, (eta, board)


def test_a_stop_and_go_host_idles_the_board(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """``Runner(queue=1)``, the benchmark's comparison: one move on the board at a time."""
    _, eta, clock, board = _run_on_sim(tmp_path, monkeypatch, strokes=8, queue=1)
    assert clock.queued_share < 0.1, clock.queued_share
    assert board > eta
