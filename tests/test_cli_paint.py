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
    assert out[1] == "['evaluate', 'mask', 'paint', 'palette', 'render', 'train'] ['robot']"


def test_paint_with_the_search_planner_writes_every_output(tmp_path):
    out = tmp_path / "out"
    r = runner.invoke(get_app(), ["paint", str(EXAMPLES / "astronaut.png"), "-o", str(out), "--planner",
                                  "search", "-n", "8", "--tiles", "2", "--tile-strokes", "2", "--size", "128",
                                  "--gif", "--svg", "-k", "4", "--png-width", "200"])
    assert r.exit_code == 0, r.output
    for name in ("strokes.json", "painting.png", "painting.gif", "painting.svg"):
        assert (out / name).stat().st_size > 0
    doc = json.loads((out / "strokes.json").read_text())
    assert len(doc["strokes"]) == 8 + 2 * 4 and len(doc["palette"]) == 4
    assert doc["meta"]["planner"] == "search" and len(doc["meta"]["source_sha256"]) == 64
    r = runner.invoke(get_app(), ["render", str(out / "strokes.json"), "--png", "--width", "64",
                                  "-o", str(tmp_path / "r")])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "r" / "painting.png").exists()


def test_palette_command(tmp_path):
    r = runner.invoke(get_app(), ["palette", str(EXAMPLES / "grace_hopper.jpg"), "-k", "5", "-o", str(tmp_path)])
    assert r.exit_code == 0, r.output
    doc = json.loads((tmp_path / "palette.json").read_text())
    assert len(doc["colors"]) == 5 and abs(sum(c["share"] for c in doc["colors"]) - 1) < 1e-3
    assert (tmp_path / "palette.png").exists()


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


def test_unknown_planner_is_an_input_error(tmp_path, capsys):
    photo = tmp_path / "a.png"
    shutil.copy(EXAMPLES / "astronaut.png", photo)
    assert run_guarded(get_app(), ["paint", str(photo), "--planner", "magic"]) == 2
    assert "unknown planner" in capsys.readouterr().err
