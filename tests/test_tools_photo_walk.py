"""tools/photo_walk.py: the photo's walk through `brushbot paint` stays short."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_the_photos_walk_through_paint_is_at_most_15_stays_and_4_returns():
    out = subprocess.run([sys.executable, str(ROOT / "tools" / "photo_walk.py")], capture_output=True, text=True,
                         check=True).stdout
    stays, files, returns = map(int, re.search(r"(\d+) stays in (\d+) files, (\d+) returns", out).groups())
    assert "cli/paint_cmd.py: paint" in out.splitlines()[0]  # the walk starts at the command
    assert files >= 4  # it follows the photo into the library
    assert stays <= 15 and returns <= 4, out
