"""`brushbot mask` end to end: overlay written, raw mask reusable with --mask."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import typer
from PIL import Image
from typer.testing import CliRunner

from brushbot.cli import mask_cmd
from brushbot.perception.mask_view import overlay

EXAMPLES = Path(__file__).parents[1] / "examples"


def _app() -> typer.Typer:
    app = typer.Typer()

    @app.callback()
    def _root() -> None:
        """test root"""

    mask_cmd.register(app)
    return app


def test_mask_command_writes_overlay_and_reusable_raw_mask(tmp_path: Path) -> None:
    runner = CliRunner()
    out, raw = tmp_path / "view.png", tmp_path / "raw.png"
    res = runner.invoke(_app(), ["mask", str(EXAMPLES / "grace_hopper.jpg"), "-o", str(out),
                                 "--raw", str(raw), "--width", "64"])
    assert res.exit_code == 0, res.output
    view = np.asarray(Image.open(out))
    assert view.shape[0] == 300 and view.shape[1] > 2 * 256  # photo | heat map | legend, at the photo's size
    grey = np.asarray(Image.open(raw))
    assert grey.shape == (75, 64) and grey.min() == 0 and grey.max() == 255
    # Feeding the raw mask back shows the same mask.
    again = tmp_path / "again.png"
    res = runner.invoke(_app(), ["mask", str(EXAMPLES / "grace_hopper.jpg"), "-o", str(again),
                                 "--mask", str(raw), "--width", "64"])
    assert res.exit_code == 0, res.output
    diff = np.abs(np.asarray(Image.open(again)).astype(int) - view.astype(int))
    assert diff.mean() < 2.0


def test_mask_command_writes_into_a_folder_named_after_the_photo(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    res = CliRunner().invoke(_app(), ["mask", str(EXAMPLES / "grace_hopper.jpg"), "--width", "32"])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "grace_hopper" / "mask.png").is_file()


def test_overlay_shows_the_mask() -> None:
    photo = np.full((40, 40, 3), 0.5, np.float32)
    mask = np.zeros((10, 10), np.float32)
    mask[:, 5:] = 1.0
    view = overlay(photo, mask).astype(int)
    assert view[:, 30:].sum() > view[:, :10].sum() + 40 * 10 * 100  # hot half is brighter


def test_mask_sheet_puts_photo_heat_map_and_legend_side_by_side() -> None:
    from brushbot.perception.mask_view import colour_bar, mask_sheet

    photo = np.zeros((40, 60, 3), np.float32)
    photo[:, :30] = 1.0
    mask = np.zeros((40, 60), np.float32)
    mask[:, 30:] = 1.0
    sheet = mask_sheet(photo, mask)
    assert sheet.shape[0] == 40 and sheet.shape[1] > 2 * 60
    assert sheet[:, :30].min() > 250 and sheet[:, 30:60].max() < 5  # the photo itself, unchanged
    bar = colour_bar(100)
    top, bottom = bar[10, 8].astype(int), bar[90, 8].astype(int)
    assert top.sum() > bottom.sum() + 200  # inferno: bright (weight 1) at the top, dark (0) below
