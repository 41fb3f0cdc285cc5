"""The evaluation loop: strokes replayed exactly, curves consistent, outputs written, CLI end to end."""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import torch
import typer
from PIL import Image
from typer.testing import CliRunner

from brushbot.core.brush import Brush
from brushbot.core.image_folder import square_target
from brushbot.core.image_io import load_image
from brushbot.evaluate import metrics
from brushbot.evaluate.outputs import grid_image
from brushbot.evaluate.runner import EvalConfig, evaluate
from brushbot.evaluate.schedule import checkpoints
from brushbot.evaluate.summary import face_within, summarise
from brushbot.planners.base import Plan
from brushbot.render.raster import blank, composite

EXAMPLES = Path(__file__).parents[1] / "examples"


@pytest.fixture(autouse=True)
def _one_thread():
    """Small tensors gain nothing from threads, and oversubscribed cores (a training job beside
    the tests) made these tests 20× slower with two: run them on one, then restore."""
    import cv2

    n, m = torch.get_num_threads(), cv2.getNumThreads()
    torch.set_num_threads(1)
    cv2.setNumThreads(1)
    yield
    torch.set_num_threads(n)
    cv2.setNumThreads(m)


@dataclass
class RandomPlanner:
    """Deterministic random strokes coloured like the target under their start point."""

    seed: int = 0
    name: str = "random"

    def plan(self, targets: torch.Tensor, strokes: int, brush: Brush, *, masks=None, canvas=None,
             progress=None) -> Plan:
        g = torch.Generator().manual_seed(self.seed)
        b, _, h, w = targets.shape
        p0 = torch.rand(b, strokes, 1, 2, generator=g) * 0.9 + 0.05
        ctrl = (p0 + (torch.rand(b, strokes, 3, 2, generator=g) - 0.5) * 0.3).clamp(0, 1)
        ij = (p0[:, :, 0] * w).long().clamp(0, w - 1)
        rgb = torch.stack([targets[i, :, ij[i, :, 1], ij[i, :, 0]].T for i in range(b)])
        return Plan(ctrl, rgb, composite(blank(b, h, w), ctrl, rgb, brush))


def faces_and_noise() -> tuple[torch.Tensor, list[str]]:
    face = square_target(load_image(EXAMPLES / "grace_hopper.jpg"), 128)
    noise = np.random.default_rng(0).random((128, 128, 3)).astype(np.float32)
    arr = np.stack([face, noise, face[:, ::-1]])
    return torch.from_numpy(np.ascontiguousarray(arr)).permute(0, 3, 1, 2).contiguous(), ["a", "b", "c"]


def test_schedule() -> None:
    steps = checkpoints(750)
    assert steps[0] == 0 and steps[-1] == 750
    assert {10, 30, 100, 200, 750} <= set(steps) and {5, 45, 190, 225, 350} <= set(steps)
    assert len(steps) == 39 and 55 not in steps
    assert checkpoints(7, every=3) == [0, 3, 6, 7]
    assert checkpoints(12, every=1) == list(range(13))


def test_in_place_replay_equals_composite() -> None:
    from brushbot.evaluate.replay import paint_in_place

    targets, _ = faces_and_noise()
    plan = RandomPlanner(seed=3).plan(targets, 30, Brush())
    canvas = blank(3, 128, 128).contiguous()
    paint_in_place(canvas, plan.ctrl[:, :13], plan.rgb[:, :13], Brush())
    paint_in_place(canvas, plan.ctrl[:, 13:], plan.rgb[:, 13:], Brush())
    assert torch.equal(canvas, composite(blank(3, 128, 128), plan.ctrl, plan.rgb, Brush()))


def test_replayed_strokes_match_the_planner_and_curves_are_sane() -> None:
    targets, names = faces_and_noise()
    cfg = EvalConfig(strokes=40, every=10, batch=2, grid_samples=2)
    planner = RandomPlanner()
    res = evaluate({"random": planner, "other": RandomPlanner(seed=1)}, targets, names, cfg)
    assert res.steps == [0, 10, 20, 30, 40]
    own = torch.cat([planner.plan(targets[i : i + 2], 40, cfg.brush).canvas for i in (0, 2)])
    np.testing.assert_allclose(res.curves["random"]["mse"][:, -1], metrics.mse(own, targets).numpy(),
                               rtol=1e-5)
    mse0 = metrics.mse(blank(3, 128, 128), targets).numpy()
    np.testing.assert_allclose(res.curves["random"]["mse"][:, 0], mse0, rtol=1e-6)
    assert np.all(res.curves["random"]["face_prob"][:, 0] == 0.0)  # a white canvas has no face
    fw = face_within(res, "random")
    assert np.all(np.diff(fw) >= 0) and 0.0 <= fw[-1] <= 1.0
    assert res.grids["random"].shape == (2, 3, 128, 128, 3)  # columns 10, 30 and the 40 budget
    assert grid_image(res, 0).shape == (2 * 256, 4 * 256, 3)
    rows = summarise(res)
    assert [r.planner for r in rows] == ["random", "other"] and list(rows[0].face_within) == [40]
    assert np.isfinite(rows[0].feature_distance)


def test_face_within_counts_any_earlier_detection() -> None:
    targets, names = faces_and_noise()
    res = evaluate({"random": RandomPlanner()}, targets[:1], names[:1], EvalConfig(strokes=2, every=1))
    res.curves["random"]["face_prob"][:] = [[0.0, 0.9, 0.1]]
    assert face_within(res, "random").tolist() == [0.0, 1.0, 1.0]


def _app() -> typer.Typer:
    from brushbot.cli import evaluate_cmd

    app = typer.Typer()

    @app.callback()
    def _root() -> None:
        """test root"""

    evaluate_cmd.register(app)
    return app


def test_the_search_planners_size_is_a_documented_option_that_reaches_them(tmp_path: Path, monkeypatch) -> None:
    from brushbot.planners import registry

    shown = CliRunner().invoke(_app(), ["evaluate", "--help"]).output
    assert "--search-candidates" in shown and "--search-rounds" in shown  # not hidden
    made = {}

    def planner_from_name(name, seed=0, **search):
        made[name] = search
        raise KeyboardInterrupt  # stop before painting

    monkeypatch.setattr(registry, "planner_from_name", planner_from_name)
    common = ["evaluate", "--images", str(tmp_path), "-o", str(tmp_path / "out"), "--policies", "search:l2"]
    CliRunner().invoke(_app(), [*common, "--search-candidates", "16", "--search-rounds", "0"])
    assert made == {"search:l2": {"candidates": 16, "rounds": 0}}
    CliRunner().invoke(_app(), common)
    assert made == {"search:l2": {}}  # the planner's own sizes


@pytest.mark.slow
def test_evaluate_command_end_to_end_with_the_search_planner(tmp_path: Path) -> None:
    images = tmp_path / "imgs"
    images.mkdir()
    for i, n in enumerate(["astronaut.png", "grace_hopper.jpg", "astronaut.png"]):
        Image.open(EXAMPLES / n).convert("RGB").save(images / f"{i}.png")
    out = tmp_path / "out"
    res = CliRunner().invoke(_app(), [
        "evaluate", "--images", str(images), "-o", str(out), "--policies", "search:l2,search:cm-l1",
        "--limit", "2", "--strokes", "12", "--every", "4", "--size", "64", "--grid-samples", "1",
        "--search-candidates", "16", "--search-rounds", "0", "--haar"])
    assert res.exit_code == 0, res.output
    with open(out / "evaluation.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2 * 2 * 5  # planners × images × checkpoints (0, 4, 8, 10 = grid column, 12)
    assert {r["planner"] for r in rows} == {"search:l2", "search:cm-l1"}
    first = [float(r["mse"]) for r in rows if r["planner"] == "search:l2" and r["image"] == "0.png"]
    assert first[-1] < first[0]  # the search planner does reduce the error
    summary = json.loads((out / "summary.json").read_text())
    assert summary["images"] == 2 and "not comparable" in summary["feature_distance_label"]
    assert {float(r["haar_face"]) for r in rows} <= {0.0, 1.0}
    assert len(summary["curves"]["search:l2"]["haar_within"]) == 5
    for name in ("face_detection.png", "errors.png"):
        assert Image.open(out / name).size[0] > 300
    assert len(list((out / "grids").glob("*.png"))) == 1
    assert "search:cm-l1" in res.output
    from results_tables import markdown

    md = markdown(summary)
    assert "| search:l2 |" in md and "≤ 10" in md and "not comparable" in md


def test_unknown_policy_is_a_clear_error() -> None:
    from brushbot.core.errors import BrushbotError
    from brushbot.planners.registry import planner_from_name

    with pytest.raises(BrushbotError):
        planner_from_name("no-such-policy")
    assert planner_from_name("search:cm-l1", candidates=8).name == "search:cm-l1"
    assert planner_from_name("greedy").reward == "cm-l1" and planner_from_name("greedy:l2").name == "greedy:l2"
    with pytest.raises(BrushbotError, match="gan"):
        planner_from_name("search:gan")
