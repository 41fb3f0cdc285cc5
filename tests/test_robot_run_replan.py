"""`robot run --camera` replanning on the simulator: the job is painted in passes, the rest of the
budget replanned from each photo in the plan's paints; every photo and replan is journaled; the
photographed sheet ends closer to the photo than painting blind on an arm with unmodelled errors;
a job interrupted mid-way, or killed while replanning, resumes the replanned plan to its end."""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest
from typer.testing import CliRunner

from brushbot.core import strokes_file
from brushbot.core.image_io import load_image, read_photo, resize_to_width, save_png
from brushbot.painter import PaintOptions, paint_image
from brushbot.planners.registry import make_planner
from brushbot.robot.errors import DeviceError
from brushbot.robot.journal import Journal
from brushbot.robot.sim import protocol_sim
from brushbot.robot.sim.arm_errors import ArmErrors
from brushbot.robot.sim.faults import Faults
from brushbot.robot.sim.paint_model import PaintModel
from brushbot.robot.sim.world import World
from test_robot_sim import _app

ROOT = Path(__file__).resolve().parents[1]
STROKES = 18
EVERY = "6"


def _plan(folder: Path, strokes: int, paints: int) -> tuple[Path, Path]:
    """A plan of the astronaut (64 px) that records its photo."""
    img = resize_to_width(load_image(ROOT / "examples" / "astronaut.png"), 64)
    photo = folder / "astronaut.png"
    save_png(photo, np.round(img[:64, :64] * 255).astype(np.uint8))
    src = read_photo(photo)
    res = paint_image(src.image, make_planner("greedy", reward="l2"),
                      PaintOptions(strokes=strokes, tiles=1, colors=paints, size=64, width_mm=190.0),
                      meta={"source": src.name, "source_sha256": src.sha256, "source_path": str(photo), "reward": "l2"})
    path = folder / "strokes.json"
    strokes_file.save(res.painting, path)
    return path, photo


@pytest.fixture(scope="module")
def planned(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    return _plan(tmp_path_factory.mktemp("plan"), STROKES, 2)


@pytest.fixture()
def env(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("BRUSHBOT_STATE_DIR", str(tmp_path / "state"))
    monkeypatch.setenv("BRUSHBOT_CONFIG_DIR", str(tmp_path / "config"))
    return tmp_path


def _world(errors: ArmErrors = ArmErrors()) -> World:
    return World(errors=errors, paint_model=PaintModel(seed=1), capacity_mm=80.0)  # runs low before each dip


def _run(name: str, strokes: Path, *extra: str) -> object:
    return CliRunner().invoke(_app(), ["robot", "run", str(strokes), "--port", f"sim://{name}",
                                       "--camera", f"simcam://{name}", "--yes", *extra])


def _resume(name: str) -> object:
    return CliRunner().invoke(_app(), ["robot", "resume", "--yes", "--port", f"sim://{name}"])


def _mixed(output: str) -> list[str]:
    """The paints the person was asked to mix while the job ran (not the preflight's list)."""
    asked = r"mix \d+ ml of paint (\d+) [^(]*\([^)]*\) into pot \d+, then press Enter"
    return re.findall(asked, " ".join(output.split()))


def test_run_with_camera_replans_the_rest_and_journals_it(planned: tuple[Path, Path], env: Path) -> None:
    strokes, _ = planned
    protocol_sim.register("rp", _world())
    try:
        r = _run("rp", strokes, "--replan-every", EVERY)
    finally:
        protocol_sim.forget("rp")
    assert r.exit_code == 0, r.output
    j = Journal.load()
    made = [e for e in j.replans if "strokes_file" in e]
    assert [e["after_strokes"] for e in made] == [6, 12], j.replans  # a pass of 6 strokes before each
    assert [e["strokes"] for e in made] == [12, 6]  # the whole rest of the budget, each time
    assert j.state == "done" and j.strokes_path == made[-1]["strokes_file"]
    assert {e["strokes"] for e in j.photos} >= {6, 12, STROKES}
    for e in made:  # each replan names the photo it was planned from
        assert e["photo"] in [p["photo"] for p in j.photos] and Path(e["strokes_file"]).exists()
    first, last = strokes_file.load(strokes), strokes_file.load(j.strokes_path)
    assert len(last) == STROKES
    assert {tuple(c) for c in last.rgb} <= {tuple(c) for c in first.rgb}  # only the plan's paints
    assert len(_mixed(r.output)) == len(set(_mixed(r.output)))  # no paint is mixed twice
    assert f"{STROKES} strokes painted" in r.output and "replanned the 12 strokes left" in r.output


@pytest.mark.slow
def test_replanning_ends_closer_to_the_photo_than_painting_blind(env: Path) -> None:
    strokes, photo = _plan(env, 36, 3)
    errors = replace(ArmErrors(), backlash_deg=2.0, sag_deg=0.5)  # what calibrating does not fit
    mse = {}
    for every in ("0", "9"):
        protocol_sim.register(f"cmp{every}", _world(errors))
        try:
            r = _run(f"cmp{every}", strokes, "--replan-every", every)
        finally:
            protocol_sim.forget(f"cmp{every}")
        assert r.exit_code == 0, r.output
        seen = cv2.cvtColor(cv2.imread(Journal.load().photos[-1]["rectified"]), cv2.COLOR_BGR2RGB) / 255.0
        target = cv2.resize(read_photo(photo).image, seen.shape[1::-1], interpolation=cv2.INTER_AREA)
        mse[every] = float(((seen - target) ** 2).mean())
    print(mse)
    assert mse["9"] < 0.95 * mse["0"], mse  # measured 0.90x


def test_a_job_cut_off_after_a_replan_resumes_the_replanned_plan(planned: tuple[Path, Path], env: Path) -> None:
    strokes, _ = planned
    protocol_sim.register("cut", _world(), Faults(disconnect={450}))
    try:
        r = _run("cut", strokes, "--replan-every", EVERY)
        assert isinstance(r.exception, DeviceError) and "then resume with" in str(r.exception), r.output
        j = Journal.load()
        assert j.state == "fault" and j.replans and j.strokes_path == j.replans[-1]["strokes_file"], j.replans
        r = _resume("cut")
    finally:
        protocol_sim.forget("cut")
    assert r.exit_code == 0, r.output
    said = re.search(r"resuming(.+?):(\d+)of(\d+)strokesdone", "".join(r.output.split()))
    assert said is not None and said[1] == j.strokes_path, r.output  # the replanned plan goes on
    assert int(said[2]) > j.replans[-1]["after_strokes"] and int(said[3]) == STROKES  # counted over the whole job
    j = Journal.load()
    assert j.state == "done" and len(strokes_file.load(j.strokes_path)) == STROKES
    assert j.photos[-1]["strokes"] == STROKES


class _Killed(Exception):
    """The host dies (kill -9): nothing after this point happens."""


def test_a_job_killed_while_replanning_replans_on_resume(planned: tuple[Path, Path], env: Path,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    strokes, _ = planned
    save = strokes_file.save

    def save_then_die(painting: object, path: Path) -> None:
        save(painting, path)  # type: ignore[arg-type]
        if ".replans" in str(path):  # the new plan is written, the journal not yet pointed at it
            raise _Killed()

    protocol_sim.register("kill", _world())
    try:
        monkeypatch.setattr(strokes_file, "save", save_then_die)
        r = _run("kill", strokes, "--replan-every", EVERY)
        assert isinstance(r.exception, _Killed)
        monkeypatch.setattr(strokes_file, "save", save)
        j = Journal.load()
        assert j.strokes_path == str(strokes.resolve()) and not j.replans and j.photos[-1]["strokes"] == 6
        r = _resume("kill")
    finally:
        protocol_sim.forget("kill")
    assert r.exit_code == 0, r.output
    assert "replanned the 12 strokes left" in r.output
    j = Journal.load()
    assert j.state == "done" and [e["after_strokes"] for e in j.replans if "strokes_file" in e] == [6, 12]
    assert len(strokes_file.load(j.strokes_path)) == STROKES


def test_without_its_photo_a_plan_is_painted_without_replanning(planned: tuple[Path, Path], env: Path) -> None:
    strokes, photo = planned
    bare = env / "bare.json"
    p = strokes_file.load(strokes)
    p.meta.pop("source_path")
    strokes_file.save(p, bare)
    r = CliRunner().invoke(_app(), ["robot", "run", str(bare), "--dry-run", "--camera", "simcam://x"])
    assert r.exit_code == 0 and "replanning off: the plan does not record its photo; give it with --target" \
        in " ".join(r.output.split()), r.output
    r = CliRunner().invoke(_app(), ["robot", "run", str(bare), "--dry-run", "--camera", "simcam://x",
                                    "--target", str(photo)])
    assert r.exit_code == 0 and "replanned after each from the photo" in " ".join(r.output.split()), r.output
    r = CliRunner().invoke(_app(), ["robot", "run", str(bare), "--dry-run", "--camera", "simcam://x",
                                    "--target", str(env / "missing.png")])
    assert r.exit_code != 0 and "no such file" in str(r.exception), r.output
    r = CliRunner().invoke(_app(), ["robot", "run", str(bare), "--dry-run", "--target", str(photo)])
    assert r.exit_code == 2 and "need --camera" in r.output
