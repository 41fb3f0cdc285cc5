"""What a user loses to a typo, a crash or an impatient Ctrl-C: nothing, and they are told."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from typer.testing import CliRunner

from brushbot.cli import robot_console, robot_run
from brushbot.core import strokes_file
from brushbot.robot.compiler import CompileOptions
from brushbot.robot.job import connect, prepare, reopen
from brushbot.robot.runner import Runner
from brushbot.robot.sim import protocol_sim
from brushbot.robot.sim.faults import Faults
from brushbot.robot.sim.world import World
from test_robot_sim import AutoUI, _app, example


@pytest.fixture()
def env(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("BRUSHBOT_STATE_DIR", str(tmp_path / "state"))
    monkeypatch.setenv("BRUSHBOT_CONFIG_DIR", str(tmp_path / "config"))
    path = tmp_path / "strokes.json"
    strokes_file.save(example(12), path)
    return path


def test_a_mistyped_port_keeps_the_paused_job(env: Path) -> None:
    protocol_sim.register("typo", World(), Faults(disconnect={300}))
    r = CliRunner().invoke(_app(), ["robot", "run", str(env), "--port", "sim://typo"], input="\n" * 20)
    assert r.exception is not None
    before = reopen().journal
    assert before.done > 0
    r = CliRunner().invoke(_app(), ["robot", "run", str(env), "--port", "COM3"], input="\n" * 20)
    assert r.exit_code != 0
    after = reopen().journal
    assert (after.done, after.port, after.state) == (before.done, before.port, before.state)
    protocol_sim.forget("typo")


def test_the_simulated_sheet_is_on_disk_before_the_port_closes(env: Path, tmp_path: Path) -> None:
    png = tmp_path / "sheet.png"
    world = World(png=png)
    protocol_sim.register("crash", world)
    job = prepare(env, None, "sim://crash", CompileOptions(), journal_path="/dev/null")
    link = connect("sim://crash")
    Runner(job.plan, job.painting, job.cal, job.opts, link, job.journal, AutoUI(link.ser), job.est.step_s).run()
    saved = cv2.cvtColor(cv2.imread(str(png)), cv2.COLOR_BGR2RGB)  # the simulator "dies" here
    assert (saved < 250).any() and np.array_equal(saved, world.image)
    protocol_sim.forget("crash")


def test_resume_starts_the_bar_where_the_job_stopped(env: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    protocol_sim.register("bar", World(), Faults(disconnect={400}))
    CliRunner().invoke(_app(), ["robot", "run", str(env), "--port", "sim://bar"], input="\n" * 20)
    done = sum(1 for u in reopen().plan.units if u.kind == "stroke" and u.end <= reopen().journal.done)
    assert done > 0
    seen: list[float] = []
    real_start = robot_console.ConsoleUI.__init__

    def spy(self: robot_console.ConsoleUI, job: object, ser: object, progress: object, task: int,
            **kw: object) -> None:
        seen.append(progress.tasks[0].completed)  # type: ignore[attr-defined]
        real_start(self, job, ser, progress, task, **kw)  # type: ignore[arg-type]

    monkeypatch.setattr(robot_run.ConsoleUI, "__init__", spy)
    r = CliRunner().invoke(_app(), ["robot", "resume"], input="\n" * 20)
    assert r.exit_code == 0, r.output
    assert seen == [done]
    assert f"{len(example(12))}/{len(example(12))} strokes" in r.output
    protocol_sim.forget("bar")


def test_ctrl_c_while_compiling_says_so(env: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def slow(*a: object, **k: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(robot_run, "prepare", slow)
    r = CliRunner().invoke(_app(), ["robot", "run", str(env), "--port", "sim://x"])
    assert r.exit_code == 130
    assert "stopped by Ctrl-C while compiling the plan: nothing moved" in r.output
