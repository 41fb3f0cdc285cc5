import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from typer.testing import CliRunner

from brushbot.cli.app import get_app

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
runner = CliRunner()
HAVE_L1 = (ROOT / "weights" / "policies" / "l1.pt").exists()


@pytest.mark.skipif(not HAVE_L1, reason="bundled l1 policy missing")
def test_paint_with_a_bundled_policy_and_tiles(tmp_path):
    out = tmp_path / "out"
    r = runner.invoke(get_app(), ["paint", str(EXAMPLES / "grace_hopper.jpg"), "-o", str(out), "--policy", "l1",
                                  "-n", "50", "--tiles", "2", "--tile-strokes", "20", "--size", "256",
                                  "--png-width", "256", "--samples", "2"])
    assert r.exit_code == 0, r.output
    doc = json.loads((out / "strokes.json").read_text())
    assert doc["meta"]["planner"] == "policy" and doc["meta"]["policy"] == "l1" and doc["meta"]["samples"] == 2
    fine = [s for s in doc["strokes"] if "width_mm" in s]  # tile strokes carry their finer width
    assert len(fine) == 20 * 4  # 2 tiles across; the photo (256 × 300) rounds to 2 rows
    assert 40 <= len(doc["strokes"]) - len(fine) <= 50  # whole pass; strokes off the canvas are dropped
    h = doc["canvas"]["height_mm"]
    pts = np.array([s["points"] for s in doc["strokes"]])  # the curve lies in its control points' hull
    assert pts[..., 0].min() >= 0 and pts[..., 0].max() <= 200.0 + 1e-6
    assert pts[..., 1].min() >= 0 and pts[..., 1].max() <= h + 1e-6


def test_middle_bundle_sets_the_middle_of_the_schedule(tmp_path):
    """``--middle-bundle 3`` (the greedy planner's own is 5) keeps the trained bundles until the
    middle ones: the same first 30 strokes as the default, different ones from there (120 strokes:
    the greedy planner's blocking-in, its first 60, reaches the middle bundles); the search
    planner refuses it."""
    plans = {}
    for extra in ([], ["--middle-bundle", "3"]):
        out = tmp_path / ("m" + "".join(extra))
        r = runner.invoke(get_app(), ["paint", str(EXAMPLES / "astronaut.png"), "-o", str(out), "-n", "120",
                                      "--tiles", "1", "--size", "128", "--png-width", "128", "-k", "0", *extra])
        assert r.exit_code == 0, r.output
        plans[len(extra)] = np.array([s["points"] for s in json.loads((out / "strokes.json").read_text())["strokes"]])
    assert np.allclose(plans[0][:30], plans[2][:30]) and not np.allclose(plans[0][30:], plans[2][30:])
    from brushbot.cli.errors import run_guarded

    code = run_guarded(get_app(), ["paint", str(EXAMPLES / "astronaut.png"), "-o", str(tmp_path / "s"),
                                   "--planner", "search", "--middle-bundle", "5"])
    assert code == 2 and not (tmp_path / "s").exists()


def test_unknown_policy_is_a_clear_error(tmp_path):
    from brushbot.cli.errors import run_guarded

    code = run_guarded(get_app(), ["paint", str(EXAMPLES / "astronaut.png"), "--planner", "policy", "--policy", "nope",
                                   "-o", str(tmp_path)])
    assert code == 2


def test_default_paint_is_the_greedy_planner_and_gan_search_is_refused(tmp_path, capsys, monkeypatch):
    """`brushbot paint` paints with the greedy planner for cm-l1 (no network), reading the photo's
    file once (its hash from the same bytes); a planner that scores strokes by a pixel loss says
    in one line that it cannot paint for gan."""
    import builtins

    from brushbot.cli.errors import run_guarded

    photo = tmp_path / "photo.png"
    photo.write_bytes((EXAMPLES / "astronaut.png").read_bytes())
    reads = []
    real_open, real_read = builtins.open, Path.read_bytes
    monkeypatch.setattr(builtins, "open", lambda f, *a, **k: reads.append(str(f)) or real_open(f, *a, **k))
    monkeypatch.setattr(Path, "read_bytes", lambda self: reads.append(str(self)) or real_read(self))
    out = tmp_path / "out"
    r = runner.invoke(get_app(), ["paint", str(photo), "-o", str(out), "-n", "10",
                                  "--tiles", "1", "--size", "64", "--png-width", "64"])
    monkeypatch.undo()
    assert r.exit_code == 0, r.output
    assert reads.count(str(photo)) == 1
    meta = json.loads((out / "strokes.json").read_text())["meta"]
    assert (meta["planner"], meta["reward"], meta["policy"]) == ("greedy", "cm-l1", None)
    for planner in ("search", "greedy"):
        code = run_guarded(get_app(), ["paint", str(EXAMPLES / "astronaut.png"), "--planner", planner,
                                       "--reward", "gan", "-o", str(tmp_path / planner)])
        err = capsys.readouterr().err.strip()
        assert code == 2 and "gan" in err and len(err.splitlines()) == 1
        assert not (tmp_path / planner).exists()
    code = run_guarded(get_app(), ["paint", str(EXAMPLES / "astronaut.png"), "--planner", "greedy", "--policy", "l2",
                                   "-o", str(tmp_path / "both")])
    assert code == 2 and "--policy applies to the policy planner" in capsys.readouterr().err


def test_train_command_end_to_end_then_resume(tmp_path):
    data = tmp_path / "data"
    data.mkdir()
    rng = np.random.default_rng(0)
    for i in range(6):
        img = np.full((48, 48, 3), 230, np.uint8)
        y, x = rng.integers(8, 30, 2)
        img[y : y + 16, x : x + 12] = rng.integers(0, 200, 3)
        Image.fromarray(img).save(data / f"{i}.png")
    run = tmp_path / "run"
    args = ["train", "--reward", "l2", "--data", str(data), "--val", str(data), "-o", str(run), "--updates", "3",
            "--warmup", "8", "--envs", "4", "--batch", "4", "--val-images", "2",
            "--lr-actor", "1e-4", "--val-every", "2"]
    r = runner.invoke(get_app(), args)
    assert r.exit_code == 0, r.output
    for name in ("checkpoint.pt", "policy.pt", "best-policy.pt", "log.csv", "curves.png"):
        assert (run / name).exists(), name
    import csv

    rows = list(csv.DictReader(open(run / "log.csv")))
    assert rows[0]["updates"] == "0" and rows[0]["val_mse_200"]  # validated where it started
    from brushbot.agent.policy_file import load_policy

    best = load_policy(run / "best-policy.pt").meta
    assert float(best["val_mse_200"]) == min(float(r["val_mse_200"]) for r in rows)
    r = runner.invoke(get_app(), [*args[:-4], "--updates", "5", "--resume", "--warmup", "8", "--envs", "4",
                                  "--batch", "4", "--val-images", "2"])
    assert r.exit_code == 0, r.output
    import torch

    assert torch.load(run / "checkpoint.pt", weights_only=False)["updates"] == 5


def test_structure_policy_trains_and_fine_tunes_only_as_structure(tmp_path):
    """`--placement structure` is kept by the policy file, and fine-tuning it as another stroke
    placement is refused with one clear line (the weights would mean something else)."""
    from brushbot.agent.policy_file import load_policy
    from brushbot.cli.errors import run_guarded

    data = tmp_path / "data"
    data.mkdir()
    rng = np.random.default_rng(1)
    for i in range(4):
        Image.fromarray(rng.integers(0, 255, (40, 40, 3), dtype=np.uint8)).save(data / f"{i}.png")
    common = ["--data", str(data), "--val", str(data), "--updates", "2", "--warmup", "8", "--envs", "4",
              "--batch", "4", "--val-images", "2", "--val-every", "2"]
    r = runner.invoke(get_app(), ["train", "--reward", "l1", "--placement", "structure", "-o", str(tmp_path / "a"),
                                  *common])
    assert r.exit_code == 0, r.output
    assert load_policy(tmp_path / "a" / "policy.pt").actor.placement.name == "structure"
    init = ["--init", str(tmp_path / "a" / "checkpoint.pt")]
    code = run_guarded(get_app(), ["train", "--reward", "l2", "-o", str(tmp_path / "b"), *init, *common])
    assert code == 2
    r = runner.invoke(get_app(), ["train", "--reward", "l2", "--placement", "structure", "-o", str(tmp_path / "c"),
                                  *init, *common])
    assert r.exit_code == 0, r.output
    code = run_guarded(get_app(), ["train", "--placement", "diagonal", "-o", str(tmp_path / "d"), *common])
    assert code == 2


def test_samples_with_the_search_planner_is_a_clear_error(tmp_path):
    from brushbot.cli.errors import run_guarded

    code = run_guarded(get_app(), ["paint", str(EXAMPLES / "astronaut.png"), "--planner", "search",
                                   "--samples", "4", "-o", str(tmp_path / "out")])
    assert code == 2
    assert not (tmp_path / "out").exists()


def test_train_command_takes_the_painting_size_and_noise(tmp_path):
    data = tmp_path / "data"
    data.mkdir()
    rng = np.random.default_rng(1)
    for i in range(4):
        Image.fromarray(rng.integers(0, 255, (48, 48, 3), dtype=np.uint8)).save(data / f"{i}.png")
    run = tmp_path / "run"
    r = runner.invoke(get_app(), ["train", "--reward", "l2", "--data", str(data), "--val", str(data), "-o", str(run),
                                  "--updates", "2", "--warmup", "8", "--envs", "4", "--batch", "4", "--val-images", "2",
                                  "--placement", "refined", "--canvas-size", "96",
                                  "--explore", "0", "--noise", "0"])
    assert r.exit_code == 0, r.output
    import torch

    cfg = torch.load(run / "checkpoint.pt", weights_only=False)["config"]
    assert (cfg["canvas_size"], cfg["explore"], cfg["noise"]) == (96, 0.0, 0.0)


def test_every_train_option_is_a_config_field_with_its_default():
    """`brushbot train` has exactly one option per field of RunConfig and TrainConfig (the brush
    aside), and each option's default is the field's: no default is written twice."""
    import dataclasses

    import typer

    from brushbot.learning.config import RunConfig, TrainConfig

    command = typer.main.get_command(get_app("train")).commands["train"]
    params = {p.name: p for p in command.params if p.name != "help"}
    fields = [f for c in (RunConfig, TrainConfig) for f in dataclasses.fields(c) if f.name != "brush"]
    assert sorted(params) == sorted(f.name for f in fields)
    for f in fields:
        want = None if f.default is dataclasses.MISSING else f.default
        assert params[f.name].default == want, f.name
    assert params["placement"].default == "refined" and TrainConfig().placement == "refined"
