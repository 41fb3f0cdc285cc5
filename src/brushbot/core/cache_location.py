"""Where brushbot keeps what it can compute again (decoded training images, content masks)."""

from __future__ import annotations

import os
from pathlib import Path

CACHE_ENV = "BRUSHBOT_CACHE"


def cache_dir() -> Path:
    """``$BRUSHBOT_CACHE``, else ``$XDG_CACHE_HOME/brushbot``, else ``~/.cache/brushbot``."""
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "brushbot"
