"""Where the commands write: a folder in the current directory unless told otherwise, checked
before any work, and never an existing file replaced without being asked."""

from __future__ import annotations

from pathlib import Path

from brushbot.core.errors import InputError


def output_folder(requested: Path | None, stem: str) -> Path:
    """``requested``, or ``./<stem>/`` in the current directory (never beside the input, which
    may be a source tree or a read-only folder). An existing file there is an error now, before
    the planning, not after it."""
    folder = requested if requested is not None else Path.cwd() / stem
    if folder.exists() and not folder.is_dir():
        raise InputError(f"{folder} is a file, expected an output folder (give another -o)")
    for parent in folder.parents:
        if parent.exists():
            if not parent.is_dir():
                raise InputError(f"{parent} is a file, so {folder} cannot be created")
            break
    return folder


def fresh(path: Path, force: bool) -> Path:
    """``path``, unless it exists and ``force`` is off: replacing a painting silently loses it."""
    if path.exists() and not force:
        raise InputError(f"{path} exists; use --force to replace it, or -o for another folder")
    return path
