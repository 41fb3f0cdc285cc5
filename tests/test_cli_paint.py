import json
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from brushbot import __version__
from brushbot.cli.app import get_app
from brushbot.cli.errors import run_guarded

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
runner = CliRunner()


def test_version():
    r = runner.invoke(get_app(), ["--version"])
    assert r.exit_code == 0 and __version__ in r.output


def test_one_command_imports_only_its_module_and_help_lists_them_all():
    """`brushbot paint …` starts without importing the other commands' modules; the whole app,
    asked for afterwards, has every command once."""
    import subprocess
    import sys

    code = ("import sys; from brushbot.cli.app import get_app; get_app('paint'); "
            "print('brushbot.cli.robot_cmd' in sys.modules, 'brushbot.cli.paint_cmd' in sys.modules); "
            "app = get_app(); get_app(); print(sorted(c.name for c in app.registered_commands), "
            "[g.name for g in app.registered_groups])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split("\n")
    assert out[0] == "False True"
    assert out[1] == "['distill', 'evaluate', 'mask', 'paint', 'palette', 'render', 'train'] ['robot']"


def test_the_command_ends_with_its_exit_code_and_all_its_output(tmp_path):
    """`brushbot` ends without the interpreter's teardown (cli/startup.py): what it printed still
    arrives whole, outputs are complete, and the exit code is the command's."""
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}  # stdout buffered, as usual
    out = tmp_path / "out"
    ok = subprocess.run([sys.executable, "-m", "brushbot", "paint", str(EXAMPLES / "astronaut.png"), "-o", str(out),
                         "-n", "6", "--tiles", "1", "--size", "64", "-k", "3", "--json"],
                        capture_output=True, text=True, env=env)
    assert ok.returncode == 0, ok.stderr
    summary = json.loads(ok.stdout)
    assert summary["strokes"] == 6 and len(json.loads((out / "strokes.json").read_text())["strokes"]) == 6
    bad = subprocess.run([sys.executable, "-m", "brushbot", "paint", str(tmp_path / "missing.png")],
                         capture_output=True, text=True, env=env)
    assert bad.returncode == 2 and bad.stderr.startswith("brushbot: error:") and len(bad.stderr.splitlines()) == 1


def test_paint_with_the_search_planner_writes_every_output(tmp_path):
    out = tmp_path / "out"
    r = runner.invoke(get_app(), ["paint", str(EXAMPLES / "astronaut.png"), "-o", str(out), "--planner",
                                  "search", "-n", "8", "--tiles", "2", "--tile-strokes", "2", "--size", "128",
                                  "--gif", "--svg", "-k", "4", "--png-width", "200"])
    assert r.exit_code == 0, r.output
    for name in ("strokes.json", "painting.png", "painting.gif", "painting.svg"):
        assert (out / name).stat().st_size > 0
    doc = json.loads((out / "strokes.json").read_text())
    assert len(doc["strokes"]) == 8 + 2 * 4 and 1 <= len(doc["palette"]) <= 4
    assert {s["color"] for s in doc["strokes"]} == set(range(len(doc["palette"])))  # every paint is used
    assert doc["meta"]["planner"] == "search" and len(doc["meta"]["source_sha256"]) == 64
    r = runner.invoke(get_app(), ["render", str(out / "strokes.json"), "--png", "--width", "64",
                                  "-o", str(tmp_path / "r")])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "r" / "painting-64px.png").exists()


def test_palette_of_a_painting_is_exactly_its_paints_with_amounts_and_recipes(tmp_path):
    out = tmp_path / "p"
    r = runner.invoke(get_app(), ["paint", str(EXAMPLES / "astronaut.png"), "-o", str(out), "--planner", "search",
                                  "-n", "12", "--size", "64", "-k", "5", "--png-width", "64"])
    assert r.exit_code == 0, r.output
    r = runner.invoke(get_app(), ["palette", str(out / "strokes.json")])
    assert r.exit_code == 0, r.output
    painted = json.loads((out / "strokes.json").read_text())["palette"]
    doc = json.loads((out / "palette.json").read_text())
    assert [c["hex"] for c in doc["colors"]] == [c["hex"] for c in painted]
    assert all(c["hex"] in r.output for c in painted)
    assert abs(sum(c["share"] for c in doc["colors"]) - 1) < 1e-3 and all(c["ml"] > 0 for c in doc["colors"])
    assert all(c["mix"] and c["mix_delta_e"] >= 0 for c in doc["colors"])
    assert (out / "palette.png").exists()
    assert run_guarded(get_app(), ["palette", str(out / "strokes.json")]) == 2  # no silent overwrite
    assert runner.invoke(get_app(), ["palette", str(out / "strokes.json"), "--force"]).exit_code == 0


def test_palette_of_a_photo_is_what_paint_starts_from(tmp_path, monkeypatch):
    from brushbot.core.image_io import load_image, resize_to_width
    from brushbot.core.palette import photo_paints

    monkeypatch.chdir(tmp_path)
    r = runner.invoke(get_app(), ["palette", str(EXAMPLES / "grace_hopper.jpg"), "-k", "5", "--size", "128"])
    assert r.exit_code == 0, r.output
    doc = json.loads((tmp_path / "grace_hopper" / "palette.json").read_text())
    want = photo_paints(resize_to_width(load_image(EXAMPLES / "grace_hopper.jpg"), 128), 5)
    assert [c["hex"] for c in doc["colors"]] == [p.hex for p in want]


def test_outputs_go_to_a_folder_named_after_the_photo_in_the_current_directory(tmp_path, monkeypatch):
    photos = tmp_path / "photos"
    photos.mkdir()
    shutil.copy(EXAMPLES / "astronaut.png", photos / "me.png")
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    r = runner.invoke(get_app(), ["paint", str(photos / "me.png"), "--planner", "search", "-n", "3", "--size", "48",
                                  "-k", "2", "--png-width", "48", "--quiet"])
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in (work / "me").iterdir()) == ["painting.png", "strokes.json"]
    assert sorted(p.name for p in photos.iterdir()) == ["me.png"]  # nothing beside the photo
    assert r.output == ""  # --quiet: no bar, no table
    r = runner.invoke(get_app(), ["render", str(work / "me" / "strokes.json"), "--width", "40"])
    assert r.exit_code == 0, r.output
    assert (work / "me" / "painting-40px.png").exists()
    before = (work / "me" / "painting-40px.png").read_bytes()
    assert run_guarded(get_app(), ["render", str(work / "me" / "strokes.json"), "--width", "40"]) == 2
    assert (work / "me" / "painting-40px.png").read_bytes() == before
    r = runner.invoke(get_app(), ["render", str(work / "me" / "strokes.json"), "--width", "40", "--force",
                                  "--upto", "1"])
    assert r.exit_code == 0 and (work / "me" / "painting-40px-upto-1.png").exists()


def test_json_summary_counts_agree_with_the_strokes_file(tmp_path):
    out = tmp_path / "j"
    r = runner.invoke(get_app(), ["paint", str(EXAMPLES / "astronaut.png"), "-o", str(out), "--planner", "search",
                                  "-n", "5", "--tiles", "2", "--tile-strokes", "2", "--size", "64", "-k", "3",
                                  "--png-width", "64", "--json", "--quiet"])
    assert r.exit_code == 0, r.output
    summary = json.loads(r.stdout)
    doc = json.loads((out / "strokes.json").read_text())
    assert summary["strokes"] == len(doc["strokes"]) == 5 + 4 * 2
    assert summary["strokes_whole"] + summary["tiles"] * summary["strokes_per_tile"] == summary["strokes"]
    assert summary["paints"] == len(doc["palette"]) <= 3 and 0 < summary["mse"] < 1


@pytest.mark.parametrize("kind", ["missing", "dir", "text", "empty"])
def test_bad_photos_give_one_line_and_exit_2_and_write_nothing(tmp_path, kind, capsys):
    photo = tmp_path / "photo.jpg"
    if kind == "dir":
        photo = tmp_path
    elif kind == "text":
        photo.write_text("not an image")
    elif kind == "empty":
        photo.write_bytes(b"")
    out = tmp_path / "out"
    code = run_guarded(get_app(), ["paint", str(photo), "-o", str(out), "--planner", "search", "-n", "1"])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("brushbot: error: ") and err.count("\n") == 1
    assert not out.exists()


def test_malformed_strokes_json_exit_3(tmp_path, capsys):
    bad = tmp_path / "s.json"
    bad.write_text('{"format": "brushbot.strokes", "version": 9}')
    code = run_guarded(get_app(), ["render", str(bad)])
    err = capsys.readouterr().err
    assert code == 3 and "version 9" in err and err.count("\n") == 1
    assert not (tmp_path / "painting.png").exists()


def test_unknown_planner_is_a_usage_error_naming_the_choices(tmp_path, capsys):
    photo = tmp_path / "a.png"
    shutil.copy(EXAMPLES / "astronaut.png", photo)
    assert run_guarded(get_app(), ["paint", str(photo), "--planner", "magic", "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("brushbot: error: ") and err.count("\n") == 1 and "policy" in err and "search" in err


def _bad_inputs(tmp: Path) -> list[list[str]]:
    """Command lines a user gets wrong, each to fail in one line with exit 2 (3: a malformed file)."""
    photo = str(EXAMPLES / "astronaut.png")
    a_file = tmp / "file.txt"
    a_file.write_text("x")
    bad_json = tmp / "bad.json"
    bad_json.write_text("{not json")
    quick = ["--planner", "search", "-n", "1", "--size", "32"]
    return [
        ["paint", photo, "--planner", "search", "--reward", "xx"],
        ["paint", photo, "-o", str(a_file), *quick],
        ["paint", photo, "-o", str(a_file / "sub"), *quick],
        ["paint", photo, "--policy", "nope"],
        ["paint", photo, "--policy", str(tmp / "missing.pt")],
        ["paint", photo, "--mask", str(tmp / "missing.png"), *quick],
        ["paint", photo, "--mask", str(a_file), *quick],
        ["paint", photo, "--strokes", "-1"],
        ["paint", photo, "--strokes", "many"],
        ["paint", photo, "--colors", "999"],
        ["paint", photo, "--size", "4"],
        ["paint", photo, "--bogus"],
        ["paint"],
        ["paint", photo, *quick, "--samples", "3"],
        ["paint", str(tmp / "missing.jpg")],
        ["paint", str(a_file)],
        ["render", str(tmp / "missing.json")],
        ["render", str(bad_json)],
        ["render", str(a_file)],
        ["render", photo],
        ["palette", str(tmp / "missing.png")],
        ["palette", str(bad_json)],
        ["palette", str(a_file)],
        ["palette", photo, "-k", "0"],
        ["mask", photo, "--width", "3"],
        ["mask", str(a_file), "-o", str(tmp / "m.png")],
        ["nosuchcommand"],
    ]


def test_bad_input_corpus_gives_one_line_and_never_a_traceback(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for args in _bad_inputs(tmp_path):
        code = run_guarded(get_app(), args)
        cap = capsys.readouterr()
        assert code in (2, 3), (args, code, cap.err)
        assert cap.err.startswith("brushbot: error: ") and cap.err.count("\n") == 1, (args, cap.err)
        assert "Traceback" not in cap.err + cap.out, args
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.json", "file.txt"]  # nothing written


def test_an_existing_file_at_o_fails_before_any_work(tmp_path, capsys, monkeypatch):
    from brushbot import paint_job

    def boom(*a, **k):
        raise AssertionError("read the photo although the output cannot be written")

    monkeypatch.setattr(paint_job, "prepare", boom)
    target = tmp_path / "exists.png"
    target.write_bytes(b"keep me")
    assert run_guarded(get_app(), ["paint", str(EXAMPLES / "astronaut.png"), "-o", str(target)]) == 2
    assert "is a file" in capsys.readouterr().err and target.read_bytes() == b"keep me"


def test_help_names_choices_defaults_and_puts_expert_options_apart():
    import re

    from brushbot.planners.policy import BUNDLED

    r = runner.invoke(get_app(), ["paint", "--help"], env={"COLUMNS": "200", "TERM": "dumb"})
    assert r.exit_code == 0
    text = "\n".join(line for line in r.output.splitlines() if "--help" not in line)  # typer's own
    assert "greedy|policy|search" in text and "l2|l1|cm-l2|cm-l1" in text
    assert all(name in text for name in BUNDLED)
    assert "<bool>" not in text and "<int" not in text and "<str>" not in text.split("Options")[1]
    assert "5 for greedy and policy" in text and "./<photo name>/" in text and "[default: (200)]" in text
    panels = re.findall(r"╭─ ([^─]+) ─", text)
    assert [p.strip() for p in panels] == ["Arguments", "Options", "Sizes and tiles",
                                           "Expert: greedy and policy planners"]
    expert = text.split("Expert: greedy and policy planners")[1]
    assert all(opt in expert for opt in ("--samples", "--late-bundle", "--middle-bundle"))
    assert "--no-exact" not in text  # measured not faster


def test_a_black_and_white_mask_weights_the_effort_and_does_not_cut_the_canvas(tmp_path):
    import numpy as np
    from PIL import Image

    from brushbot.core.image_io import load_image, resize_to_width

    mask = np.zeros((64, 64), np.uint8)
    mask[:, :32] = 255  # only the left half matters
    Image.fromarray(mask).save(tmp_path / "mask.png")
    out = tmp_path / "m"
    r = runner.invoke(get_app(), ["paint", str(EXAMPLES / "astronaut.png"), "-o", str(out), "--planner", "search",
                                  "-n", "40", "--size", "64", "-k", "0", "--png-width", "64", "--mask",
                                  str(tmp_path / "mask.png"), "--json", "--quiet"])
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["reward"] == "cm-l2"  # the masked form of the default loss
    target = resize_to_width(load_image(EXAMPLES / "astronaut.png"), 64)
    painted = np.asarray(Image.open(out / "painting.png").convert("RGB"), np.float32) / 255
    err = ((painted - target) ** 2).mean(-1)
    paper = ((1.0 - target) ** 2).mean(-1)
    assert err[:, 32:].mean() < 0.5 * paper[:, 32:].mean()  # the unimportant half is painted too
    assert err[:, :32].mean() < err[:, 32:].mean()  # ... less closely than the important one


def test_tiles_wholly_outside_a_users_mask_get_no_finer_pass():
    import numpy as np

    from brushbot.core.brush import Brush
    from brushbot.planners.search import SearchPlanner
    from brushbot.planners.tiling import plan_tiled

    image = np.random.default_rng(0).random((64, 64, 3)).astype(np.float32)
    mask = np.zeros((64, 64), np.float32)
    mask[:20, :20] = 1.0  # white only in the top-left tile
    planner = SearchPlanner(candidates=16, rounds=1)
    st = plan_tiled(planner, image, Brush(), 3, 2, 2, whole_px=32, tile_px=32, mask=mask,
                    skip_tiles_below=0.05)
    assert (st.whole, st.tiles, len(st.ctrl)) == (3, 1, 3 + 2)
    st = plan_tiled(planner, image, Brush(), 3, 2, 2, whole_px=32, tile_px=32, mask=mask)
    assert (st.tiles, len(st.ctrl)) == (4, 3 + 4 * 2)
