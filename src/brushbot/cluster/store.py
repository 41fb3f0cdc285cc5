"""Finished shards on disk: one ``.npz`` of arrays per shard, written atomically as it completes,
so a stopped run loses only the shards in flight and the same command again skips the rest."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from brushbot.core.atomic import atomic_path

Arrays = dict[str, np.ndarray]


def safe_name(text: str) -> str:
    """A shard key's readable part as a file name (a planner may be ``search:l2`` or a path)."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text)[-60:]


class ShardStore:
    """A folder of shard results keyed by name (names carry a fingerprint of their inputs)."""

    def __init__(self, folder: Path) -> None:
        self.folder = Path(folder)

    def path(self, key: str) -> Path:
        return self.folder / f"{key}.npz"

    def has(self, key: str) -> bool:
        return self.path(key).is_file()

    def save(self, key: str, arrays: Arrays) -> None:
        with atomic_path(self.path(key), suffix=".npz") as tmp, open(tmp, "wb") as fh:
            np.savez(fh, **arrays)

    def load(self, key: str) -> Arrays:
        with np.load(self.path(key), allow_pickle=False) as doc:
            return {k: doc[k] for k in doc.files}


class MemoryStore:
    """A store that keeps nothing on disk (a run with no folder, e.g. an in-memory evaluation)."""

    def __init__(self) -> None:
        self.items: dict[str, Arrays] = {}

    def has(self, key: str) -> bool:
        return key in self.items

    def save(self, key: str, arrays: Arrays) -> None:
        self.items[key] = arrays

    def load(self, key: str) -> Arrays:
        return self.items[key]
