"""Finding bundled weight files, both in a source checkout and in an installed wheel.

Weights live in the repository's top-level ``weights/`` folder. Wheels carry the same folder as the
package data ``brushbot._weights``; a source checkout (editable install, tests) has only the folder.
``BRUSHBOT_WEIGHTS`` (a directory) overrides both, for users who keep weights elsewhere.
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

from brushbot.core.errors import BrushbotError

#: src/brushbot/perception/weights_path.py → the repository root is three folders up from here.
REPO_WEIGHTS = Path(__file__).resolve().parents[3] / "weights"
ENV_VAR = "BRUSHBOT_WEIGHTS"


class MissingWeightsError(BrushbotError):
    """A bundled weight file is not where the installation should have put it."""

    exit_code = 1


def candidates(name: str) -> list[Path]:
    """Every place ``name`` (a path relative to ``weights/``) is looked for, in order."""
    found: list[Path] = []
    env = os.environ.get(ENV_VAR)
    if env:
        found.append(Path(env) / name)
    try:
        found.append(Path(str(resources.files("brushbot._weights").joinpath(name))))
    except (ModuleNotFoundError, TypeError):
        pass
    found.append(REPO_WEIGHTS / name)
    return found


def weights_file(name: str) -> Path:
    """The first existing copy of ``weights/<name>``; a clear error when there is none."""
    places = candidates(name)
    for path in places:
        if path.is_file():
            return path
    where = ", ".join(str(p) for p in places)
    raise MissingWeightsError(f"weight file {name!r} not found (looked in: {where}); reinstall brushbot")
