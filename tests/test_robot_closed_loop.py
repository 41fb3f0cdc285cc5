"""Painting in passes that look at the paper: on a simulated arm whose brush runs dry and skips,
planning each pass from the photographed canvas ends closer to the photo than planning the whole
budget blind, and the planner is handed what the camera saw."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from brushbot.core.image_io import load_image, resize_to_width
from brushbot.core.painting import Painting
from brushbot.core.palette import photo_paints
from brushbot.planners.registry import make_planner
from brushbot.robot import calibration as calib
from brushbot.robot.camera.closed_loop import LoopOptions, paint_in_passes
from brushbot.robot.camera.compare import crop_canvas
from brushbot.robot.camera.rectify import rectify
from brushbot.robot.compiler import CompileOptions, compile_plan
from brushbot.robot.estimate import estimate
from brushbot.robot.job import connect
from brushbot.robot.journal import Journal
from brushbot.robot.runner import Runner
from brushbot.robot.sim import protocol_sim
from brushbot.robot.sim.camera import photograph
from brushbot.robot.sim.human import SimulatedHuman
from brushbot.robot.sim.paint_model import PaintModel
from brushbot.robot.sim.world import World

ROOT = Path(__file__).resolve().parents[1]


def _paint(target: np.ndarray, passes: int, seen: list[np.ndarray]) -> float:
    cal = calib.Calibration()
    world = World(paint_model=PaintModel(), capacity_mm=120.0)  # runs low before each dip
    protocol_sim.register(f"loop{passes}", world, reset_on_open=False)
    link = connect(f"sim://loop{passes}")

    def paint_and_look(painting: Painting) -> np.ndarray:
        plan = compile_plan(painting, cal, CompileOptions())
        scratch = Journal("", "", None, cal.sha256(), "", {}, len(plan.steps), path=os.devnull)
        human = SimulatedHuman(link.ser)
        Runner(plan, painting, cal, CompileOptions(), link, scratch, human, estimate(plan).step_s).run()
        r = rectify(photograph(world, shot=len(seen)), cal.paper.width_mm, cal.paper.height_mm)
        seen.append(crop_canvas(r.sheet, r.px_per_mm, (cal.paper.width_mm, cal.paper.height_mm), (190.0, 190.0)))
        return seen[-1]

    try:
        res = paint_in_passes(target, make_planner("greedy"), photo_paints(target, 6, seed=0),
                              LoopOptions(strokes=30, passes=passes, width_mm=190.0), paint_and_look)
    finally:
        link.ser.close()
        protocol_sim.forget(f"loop{passes}")
    assert len(res.paintings) == passes and sum(len(p) for p in res.paintings) == 30
    return float(((res.photos[-1] - target) ** 2).mean())


def test_planning_from_the_photo_beats_planning_blind(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("BRUSHBOT_STATE_DIR", str(tmp_path))
    target = np.ascontiguousarray(resize_to_width(load_image(ROOT / "examples" / "astronaut.png"), 64),
                                  dtype=np.float32)
    blind = _paint(target, 1, [])
    seen: list[np.ndarray] = []
    looked = _paint(target, 3, seen)
    assert len(seen) == 3
    print(f"blind {blind:.4f}, looked {looked:.4f}")
    assert looked < 0.9 * blind, (looked, blind)
