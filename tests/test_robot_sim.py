"""The simulator end to end: the painting matches the planned render, and under injected faults
every planned brush movement happens exactly once (only an in-flight segment whose
acknowledgement was lost to a board reset may be retraced)."""

from __future__ import annotations

import errno
from pathlib import Path

import numpy as np
import pytest
import serial
import typer
from typer.testing import CliRunner

from brushbot.core import strokes_file
from brushbot.core.brush import Brush, Canvas
from brushbot.core.painting import Painting, PaletteColor
from brushbot.render.export import render_painting
from brushbot.robot import calibration as calib
from brushbot.robot import servo
from brushbot.robot.compiler import CompileOptions
from brushbot.robot.errors import DeviceError, JobError
from brushbot.robot.job import connect, prepare, reopen
from brushbot.robot.link import Link
from brushbot.robot.runner import Paused, Runner
from brushbot.robot.sim import device, protocol_sim
from brushbot.robot.sim.faults import Faults
from brushbot.robot.sim.world import World
from brushbot.robot.transport import describe_open_error, open_port


def example(n: int = 36, seed: int = 3) -> Painting:
    rng = np.random.default_rng(seed)
    p0 = rng.uniform(0.08, 0.92, (n, 1, 2))
    ctrl = np.concatenate([p0, p0 + rng.normal(0, 0.12, (n, 2, 2))], 1).clip(0.0, 1.0)  # edges too
    pal = [PaletteColor(tuple(rng.random(3)), 0.25) for _ in range(4)]
    col = rng.integers(0, 4, n)
    return Painting.from_arrays(Canvas(200.0, 1.0), Brush(), ctrl, np.array([pal[c].rgb for c in col]),
                                color=col, palette=pal)


@pytest.fixture()
def env(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("BRUSHBOT_STATE_DIR", str(tmp_path / "state"))
    monkeypatch.setenv("BRUSHBOT_CONFIG_DIR", str(tmp_path / "config"))
    path = tmp_path / "strokes.json"
    strokes_file.save(example(), path)
    return path


class AutoUI:
    """The test's stand-in for the human: fills pots when asked; presses Ctrl-C when the progress
    bar reaches each of ``pause_at`` units (the request stands until the pause menu shows)."""

    def __init__(self, ser: object, pause_at: tuple[int, ...] = (), choices: tuple[str, ...] = ()) -> None:
        self.ser, self.asked, self.units = ser, [], 0
        self.pause_at, self.choices = pause_at, list(choices)
        self.wants_pause = False
        self.paused_at: list[int] = []

    def change_brush(self, brush_mm: float) -> None:
        self.asked.append((-1, -1, 0.0, None))
        self.ser.change_brush(brush_mm)  # type: ignore[attr-defined]

    def ask_mix(self, color: int, hex_color: str, share: float, pot: int, ml: float = 0.0,
                previous: str | None = None) -> None:
        self.asked.append((color, pot, ml, previous))
        if pot >= 0:  # a prompt with no pot is a brush change
            self.ser.fill_pot(pot, hex_color)  # type: ignore[attr-defined]

    def confirm_pots(self, pots: list[tuple[int, int, str]]) -> None:
        self.confirmed = pots
        for pot, _, hex_color in pots:
            self.ser.fill_pot(pot, hex_color)  # type: ignore[attr-defined]

    def progress(self, *a: object) -> None:
        self.units += 1
        self.wants_pause |= self.units in self.pause_at

    def pause_requested(self) -> bool:
        return self.wants_pause and bool(self.choices)

    def pause_menu(self) -> str:
        self.wants_pause = False
        self.paused_at.append(self.units)
        return self.choices.pop(0)

    def note(self, text: str) -> None:
        pass


def run_until_done(strokes: Path, name: str, max_runs: int = 20, cal: Path | None = None,
                   forget_pots: bool = False, opts: CompileOptions | None = None) -> tuple[int, object]:
    """Start a job, then resume after every fault, as a user following the printed hint would
    (``forget_pots``: the simulated pots are emptied at each fault, as a restarted simulator's)."""
    job = prepare(strokes, cal, f"sim://{name}", opts or CompileOptions())
    job.journal.save()
    runs = 0
    while True:
        runs += 1
        assert runs <= max_runs
        if runs > 1:
            job = reopen()
        link = connect(f"sim://{name}")
        try:
            Runner(job.plan, job.painting, job.cal, job.opts, link, job.journal, AutoUI(link.ser),
                   job.est.step_s).run(resume=runs > 1)
            return runs, job
        except DeviceError as exc:
            assert "reset" in str(exc) or "connection" in str(exc) or "no reply" in str(exc)
            if forget_pots:
                protocol_sim.entry(name)["world"].pot_colors[:] = ["#000000"] * 10
        finally:
            link.ser.close()


def iou(world: World, painting: Painting) -> float:
    img = world.canvas_image(painting.canvas)
    ref = render_painting(painting, img.shape[1])
    a, b = img.min(axis=2) < 250, ref.min(axis=2) < 250  # paint vs the white sheet
    return float((a & b).sum() / (a | b).sum())


def paint_counts(world: World, job: object) -> np.ndarray:
    """For each planned painting segment, how often the sim completed exactly that movement; every
    completed movement must be a planned one, painted in its stroke's colour."""
    plan = job.plan  # type: ignore[attr-defined]
    segs, colors = [], []
    for u in plan.units:
        if u.kind == "stroke":
            for k in range(u.start, u.end):
                if plan.steps[k].kind == "paint":
                    segs.append((plan.steps[k - 1].tip, plan.steps[k].tip))
                    colors.append(plan.colors[u.color])
    a = world.sheet.to_canvas(np.array([s[0] for s in segs]))
    b = world.sheet.to_canvas(np.array([s[1] for s in segs]))
    done = [m for m in world.moves if m.complete]
    ms = np.array([m.start for m in done])
    me = np.array([m.end for m in done])
    hit = ((np.linalg.norm(a[:, None] - ms[None], axis=-1) < 0.5)
           & (np.linalg.norm(b[:, None] - me[None], axis=-1) < 0.5))
    assert hit.any(axis=0).all(), "the arm completed a painting move that is not in the plan"
    wrong = [(int(s), colors[s], done[m].color) for s, m in zip(*np.nonzero(hit), strict=True)
             if done[m].color != colors[s]]
    assert not wrong, f"{len(wrong)} segments painted in the wrong colour, e.g. {wrong[:3]}"
    return hit.sum(axis=1)


def test_simulated_painting_matches_the_planned_render(env: Path) -> None:
    world = World(px_per_mm=2.0)
    protocol_sim.register("clean", world)
    runs, job = run_until_done(env, "clean")
    assert runs == 1
    assert iou(world, job.painting) >= 0.95
    counts = paint_counts(world, job)
    assert (counts == 1).all()
    assert world.events["dry_mm"] == 0 and world.events["smears"] == 0
    assert world.events["dips"] == sum(job.plan.stats["dips"].values())
    assert world.events["dunks"] == world.events["wipes"] == sum(job.plan.stats["cleans"].values())
    arm_s = protocol_sim.entry("clean")["fw"].skew  # the simulated arm's own clock
    print(f"estimate {job.est.total_s:.1f} s, simulated arm clock {arm_s:.1f} s")
    assert abs(job.est.total_s - arm_s) <= 0.10 * arm_s, (job.est.total_s, arm_s)
    protocol_sim.forget("clean")


FAULTS = [
    # noisy link only: retransmissions, firmware-side dedup
    ("noisy", dict(drop=0.02, garbage=0.02, noise=0.02, latency=0.01, latency_s=0.12, drop_cmd=0.01), True),
    # board resets mid-move (and on every reopen, like an Uno), cable pulled twice
    ("uno", dict(drop=0.01, garbage=0.01, reset={180, 900}, disconnect={500, 1400}), True),
    # a board that keeps running when the cable comes back (no reset on open): status settles it
    ("nodtr", dict(drop=0.01, disconnect={300, 700, 1100, 1500}), False),
]


@pytest.mark.parametrize("name,faults,reset_on_open", FAULTS, ids=[f[0] for f in FAULTS])
def test_exactly_once_under_faults(env: Path, name: str, faults: dict, reset_on_open: bool) -> None:
    world = World(px_per_mm=2.0)
    protocol_sim.register(name, world, Faults(seed=7, **faults), reset_on_open=reset_on_open)
    # The fault move counts are placed along the job in the planned order (the colour order is
    # shorter: fewer cleans, so the last faults would fall after its end).
    runs, job = run_until_done(env, name, opts=CompileOptions(order="plan"))
    counts = paint_counts(world, job)
    assert counts.min() == 1, "a planned segment was never painted"
    lost_acks = world.events["disconnects"] if reset_on_open else 0
    assert (counts > 1).sum() <= lost_acks and counts.max() <= 2
    assert sorted(u.stroke for u in job.plan.units if u.kind == "stroke") == list(range(len(job.painting)))
    assert iou(world, job.painting) >= 0.95
    assert world.events["dry_mm"] == 0 and world.events["smears"] == 0
    expected_runs = 1 + len(faults.get("reset", ())) + len(faults.get("disconnect", ()))
    assert runs == expected_runs
    assert reopen().journal.state == "done"
    protocol_sim.forget(name)


def _move_number(plan: object, step: int) -> int:
    """The simulator's move count at which a fault-free first run sends plan step ``step``."""
    return sum(1 for s in plan.steps[: step + 1] if s.kind != "prompt")  # type: ignore[attr-defined]


def test_resume_trusts_the_boards_last_move_after_a_lost_ack(env: Path) -> None:
    """The cable is pulled right after painting moves, their acks lost; the board kept running, so
    its ``last`` says they were done: no segment may be painted twice."""
    job = prepare(env, None, "sim://x", CompileOptions())
    paint = [k for k, s in enumerate(job.plan.steps) if s.kind == "paint"]
    cuts = {_move_number(job.plan, paint[i]) for i in (len(paint) // 5, len(paint) // 2, 4 * len(paint) // 5)}
    world = World(px_per_mm=2.0)
    protocol_sim.register("last", world, Faults(disconnect=cuts), reset_on_open=False)
    runs, job = run_until_done(env, "last")
    assert runs == 1 + len(cuts)
    counts = paint_counts(world, job)
    assert (counts == 1).all(), f"segments painted {counts.max()} times"
    protocol_sim.forget("last")


def test_resume_refuses_changed_strokes_or_calibration(env: Path) -> None:
    protocol_sim.register("refuse", World(), Faults(disconnect={200}))
    job = prepare(env, None, "sim://refuse", CompileOptions())
    job.journal.save()
    link = connect("sim://refuse")
    with pytest.raises(DeviceError):
        Runner(job.plan, job.painting, job.cal, job.opts, link, job.journal, AutoUI(link.ser),
               job.est.step_s).run()
    assert 0 < reopen().journal.done < len(job.plan.steps)
    calib.save(calib.Calibration(press_mm=1.5))
    with pytest.raises(JobError, match="calibration changed"):
        reopen()
    calib.default_path().unlink()
    reopen()  # back to the same (default) calibration: fine again
    env.write_text(env.read_text().replace('"id": 3,', '"id": 3 ,'))
    with pytest.raises(JobError, match="changed since the job started"):
        reopen()
    protocol_sim.forget("refuse")


def test_pause_menu_skip_redip_and_park(env: Path) -> None:
    world = World()
    protocol_sim.register("pause", world)
    job = prepare(env, None, "sim://pause", CompileOptions())
    link = connect("sim://pause")
    ui = AutoUI(link.ser, pause_at=(12, 20, 30), choices=("redip", "skip", "park"))
    runner = Runner(job.plan, job.painting, job.cal, job.opts, link, job.journal, ui, job.est.step_s)
    with pytest.raises(Paused):
        runner.run()
    # at most one unit later: the moves already sent ahead finish the unit they are in first
    assert all(0 <= b - a <= 1 for a, b in zip((12, 20, 30), ui.paused_at, strict=True)), ui.paused_at
    link.ser.close()
    j = reopen().journal
    assert j.state == "paused" and len(j.skipped) == 1
    link = connect("sim://pause")
    job = reopen()
    Runner(job.plan, job.painting, job.cal, job.opts, link, job.journal, AutoUI(link.ser),
           job.est.step_s).run(resume=True)
    counts = paint_counts(world, job)
    skipped = int(np.nonzero(job.painting.ids == j.skipped[0])[0][0])
    n_segs = [sum(1 for k in range(u.start, u.end) if job.plan.steps[k].kind == "paint")
              for u in job.plan.units if u.kind == "stroke"]
    order = [u.stroke for u in job.plan.units if u.kind == "stroke"]
    start = sum(n_segs[: order.index(skipped)])
    assert (counts[start : start + n_segs[order.index(skipped)]] == 0).all()  # the skipped stroke
    assert np.delete(counts, range(start, start + n_segs[order.index(skipped)])).min() == 1
    protocol_sim.forget("pause")


def _app() -> typer.Typer:
    from brushbot.cli import robot_cmd

    app = typer.Typer()
    robot_cmd.register(app)

    @app.callback()
    def _root() -> None:
        pass

    return app


def test_cli_run_prompts_disconnect_then_resume(env: Path) -> None:
    world = World()
    protocol_sim.register("cli", world, Faults(disconnect={600}))
    runner = CliRunner()
    r = runner.invoke(_app(), ["robot", "run", str(env), "--port", "sim://cli"], input="\n" * 20)
    assert isinstance(r.exception, DeviceError), r.output
    assert "resume with: brushbot robot resume" in str(r.exception)
    assert "into pot 1, then press Enter" in r.output and "preflight" in r.output
    r = runner.invoke(_app(), ["robot", "resume"], input="\n" * 20)
    assert r.exit_code == 0, r.output
    assert "done:" in r.output
    job = reopen()
    assert iou(world, job.painting) >= 0.95
    assert paint_counts(world, job).min() == 1
    r = runner.invoke(_app(), ["robot", "estimate", str(env)])
    assert r.exit_code == 0 and "per colour" in r.output
    r = runner.invoke(_app(), ["robot", "run", str(env), "--dry-run"])
    assert r.exit_code == 0 and "nothing moved" in r.output
    protocol_sim.forget("cli")


def test_clear_errors_for_ports(monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(DeviceError, match="no such port: /dev/ttyNOPE"):
        open_port("/dev/ttyNOPE")
    assert "dialout" in describe_open_error("/dev/ttyACM0", serial.SerialException(errno.EACCES, "x"))
    assert "busy" in describe_open_error("/dev/ttyACM0", serial.SerialException(errno.EBUSY, "x"))
    assert "busy" in describe_open_error(
        "/dev/ttyACM0", serial.SerialException("Could not exclusively lock port /dev/ttyACM0"))
    with pytest.raises(DeviceError, match="no handshake from loop://"):
        Link(open_port("loop://")).handshake(boot_timeout_s=0.3)  # echoes our lines: nobody answers
    monkeypatch.setattr(device, "PROTOCOL_VERSION", 3)
    with pytest.raises(DeviceError, match="wrong firmware on sim://old: it speaks protocol 3"):
        connect("sim://old")
    protocol_sim.forget("old")


def test_guarded_cli_prints_one_line_and_exit_codes(env: Path, capsys: pytest.CaptureFixture[str]) -> None:
    errors = pytest.importorskip("brushbot.cli.errors", reason="CLI shell not importable here")
    assert errors.run_guarded(_app(), ["robot", "run", "missing.json", "--port", "sim://x"]) == 2
    assert capsys.readouterr().err.startswith("brushbot: error: no such file")
    assert errors.run_guarded(_app(), ["robot", "run", str(env), "--port", "/dev/ttyNOPE"]) == 4
    err = capsys.readouterr().err
    assert err == ("brushbot: error: no such port: /dev/ttyNOPE "
                   "(run `brushbot robot ports` to list connected boards)\n")


def test_cli_ctrl_c_at_a_prompt_pauses_with_exit_130(env: Path) -> None:
    """Ctrl-C (or the end of input) at the mixing prompt: exit 130, journal paused, hint printed."""
    strokes_file.save(example(8), env)  # the resume paints them all: 8 strokes show it as well as 36
    protocol_sim.register("ctrlc", World())
    r = CliRunner().invoke(_app(), ["robot", "run", str(env), "--port", "sim://ctrlc"], input="\n")
    assert r.exit_code == 130, r.output
    assert "resume with: brushbot robot resume" in r.output
    assert reopen().journal.state == "paused"
    r = CliRunner().invoke(_app(), ["robot", "resume"], input="\n" * 20)
    assert r.exit_code == 0, r.output
    protocol_sim.forget("ctrlc")


def test_host_caps_speeds_and_makes_the_first_move_slowly() -> None:
    """From a pose the host did not choose, the first move is slow; no move is faster than the cap."""
    from brushbot.robot import link as link_mod

    protocol_sim.register("caps", World())
    link = connect("sim://caps")
    fw = protocol_sim.entry("caps")["fw"]
    def ramped_s(deg: float, speed: float) -> float:  # at full speed, plus the ramps from and to rest
        return len(servo.lead_steps(int(deg * 100), servo.per_frame(speed), 0, 0)) * servo.FRAME_S

    t0 = fw.skew
    assert link.move((90, 60, 90, 90, 90, 73), 300.0, 0.1).ok  # 30° at the first-move speed
    assert fw.skew - t0 == pytest.approx(ramped_s(30.0, link_mod.FIRST_DEG_S), abs=0.021)  # and the wire
    t0 = fw.skew
    assert link.move((90, 120, 90, 90, 90, 73), 300.0, 0.1).ok  # 60° at the cap, not at 300 °/s
    assert fw.skew - t0 == pytest.approx(ramped_s(60.0, link_mod.MAX_DEG_S), abs=0.021)
    link.ser.close()
    protocol_sim.forget("caps")


def test_dry_run_preview_paints_what_this_arm_would(env: Path, tmp_path: Path) -> None:
    """--dry-run --preview: the planned painting on a simulated arm built from the calibration; with
    the arm error model the same uncalibrated arm visibly misses (brush above the paper)."""
    import cv2

    scores = {}
    for errors in (None, "typical"):
        png = tmp_path / f"preview-{errors}.png"
        args = ["robot", "run", str(env), "--dry-run", "--preview", str(png)]
        r = CliRunner().invoke(_app(), args + (["--sim-errors", errors] if errors else []))
        assert r.exit_code == 0, r.output
        assert "nothing moved" in r.output
        img = cv2.cvtColor(cv2.imread(str(png)), cv2.COLOR_BGR2RGB)
        ref = render_painting(strokes_file.load(env), 400)
        img = cv2.resize(img, (400, 400), interpolation=cv2.INTER_NEAREST)  # the sheet as built may differ a little
        a, b = img.min(axis=2) < 250, ref.min(axis=2) < 250
        scores[errors] = float((a & b).sum() / (a | b).sum())
    print("preview IoU", scores)
    assert scores[None] >= 0.95 and scores["typical"] < 0.8, scores
    with pytest.raises(JobError):
        reopen()  # a preview is no job: nothing to resume


def test_ctrl_c_while_connecting_pauses_the_job(env: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from brushbot.cli import robot_run

    def interrupted(port: str) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(robot_run, "connect", interrupted)
    r = CliRunner().invoke(_app(), ["robot", "run", str(env), "--port", "sim://never"])
    assert r.exit_code == 130 and "resume with: brushbot robot resume" in r.output
    assert reopen().journal.state == "paused"
