"""The camera loop on the simulator: the printed markers are found, a photo seen in perspective
under a falling-off warm lamp is rectified to the sheet's true colours, and `robot run --camera`
logs a photo and its difference from the plan after each pass."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from typer.testing import CliRunner

from brushbot.robot.camera.markers import PLACES, MarkerLayout
from brushbot.robot.camera.rectify import SheetNotFound, find_markers, rectify
from brushbot.robot.job import reopen
from brushbot.robot.sim import protocol_sim
from brushbot.robot.sim.camera import photograph
from brushbot.robot.sim.world import World
from test_robot_sim import _app, env  # noqa: F401 - env is a fixture


def test_marker_page_prints_eight_markers_at_their_size(tmp_path: Path) -> None:
    out = tmp_path / "markers.png"
    r = CliRunner().invoke(_app(), ["robot", "markers", str(out)])
    assert r.exit_code == 0, r.output
    found = find_markers(cv2.imread(str(out)))
    assert sorted(found) == list(range(len(PLACES)))
    side_mm = np.mean([np.linalg.norm(c[1] - c[0]) for c in found.values()]) / (300 / 25.4)
    assert abs(side_mm - MarkerLayout().marker_mm) < 0.2, side_mm
    r = CliRunner().invoke(_app(), ["robot", "markers", str(tmp_path / "markers.pdf")])
    assert r.exit_code != 0 and not (tmp_path / "markers.pdf").exists()


def test_rectified_photo_has_the_sheets_colours_under_an_uneven_lamp() -> None:
    world = World()
    world.image[100:300, 100:300] = (128, 64, 200)  # a painted patch in the middle of the sheet
    r = rectify(photograph(world), world.paper.width_mm, world.paper.height_mm, px_per_mm=world.px_per_mm)
    assert r.found == tuple(range(8)) and r.reproj_mm < 0.5
    assert r.sheet.shape == world.image.shape
    patch = r.sheet[120:280, 120:280].reshape(-1, 3).mean(0) * 255
    assert np.abs(patch - (128, 64, 200)).max() < 3.0, patch  # an even, neutral correction is 13-21 off
    paper = r.sheet[10:90].reshape(-1, 3)
    assert np.percentile(paper, 5) > 0.95


def test_a_photo_without_enough_markers_says_which_it_sees() -> None:
    world = World()
    photo = photograph(world)
    found = find_markers(photo)
    covered = np.full_like(photo, 90)  # a hand or the arm hides all but two markers
    for i in (2, 3):
        (x0, y0), (x1, y1) = found[i].min(0).astype(int) - 20, found[i].max(0).astype(int) + 20
        covered[y0:y1, x0:x1] = photo[y0:y1, x0:x1]
    with pytest.raises(SheetNotFound, match=r"sees 2 of the 8 markers around the sheet \(top-right, right\)"):
        rectify(covered, world.paper.width_mm, world.paper.height_mm)


def test_run_with_camera_logs_a_photo_after_every_pass(env: Path, tmp_path: Path) -> None:  # noqa: F811
    protocol_sim.register("cam", World())
    r = CliRunner().invoke(_app(), ["robot", "run", str(env), "--port", "sim://cam", "--camera", "simcam://cam"],
                           input="\n" * 20)
    assert r.exit_code == 0, r.output
    job = reopen()
    j, plan = job.journal, job.plan
    passes = {sum(v.kind == "stroke" and v.end <= u.end for v in plan.units) for u in plan.units if u.kind == "clean"}
    assert [e["strokes"] for e in j.photos] == sorted(passes | {36})  # one photo per colour, one at the end
    assert len(j.photos) >= 3
    for e in j.photos:
        assert e["markers"] == 8 and Path(e["photo"]).exists() and Path(e["difference"]).exists()
        assert e["mse"] < 0.02, e  # the simulated arm paints the plan; the photo must show it
    assert "photo after 36 strokes: mse" in r.output
    protocol_sim.forget("cam")


def test_a_camera_that_cannot_be_opened_fails_before_anything_moves(env: Path) -> None:  # noqa: F811
    protocol_sim.register("nocam", World())
    r = CliRunner().invoke(_app(), ["robot", "run", str(env), "--port", "sim://nocam", "--camera", "/dev/nocam"])
    assert r.exit_code != 0 and "camera /dev/nocam: cannot be opened" in str(r.exception)
    assert protocol_sim.entry("nocam")["world"].moves == []
    protocol_sim.forget("nocam")
