"""Running a set of shards: skip the finished ones, send the rest to an engine, keep each result
as it arrives, and report the shards that failed every try instead of losing the run.

A shard is a function of one picklable task returning a dict of NumPy arrays; the caller names
it by a key that carries a fingerprint of everything its result depends on
(``cluster/fingerprint.py``), so a finished shard is only reused for the very same work.
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import AbstractContextManager
from dataclasses import dataclass, field
from typing import Any, Protocol

from brushbot.cluster.engine import Engine
from brushbot.cluster.store import Arrays
from brushbot.core.errors import BrushbotError

#: ``progress(units_done, units_total)``: units are what the caller counts (images, paintings).
Progress = Callable[[int, int], None]


class Store(Protocol):
    def has(self, key: str) -> bool: ...
    def save(self, key: str, arrays: Arrays) -> None: ...
    def load(self, key: str) -> Arrays: ...


@dataclass
class Shard:
    key: str  #: unique, file-safe, with a fingerprint of the inputs
    task: Any  #: the picklable argument of the shard function
    units: int = 1  #: its share of the progress bar


@dataclass
class ShardRun:
    results: dict[str, Arrays] = field(default_factory=dict)
    failed: dict[str, str] = field(default_factory=dict)  #: key → one-line error
    reused: int = 0  #: shards found finished on disk


class ShardsFailed(BrushbotError):
    """Some shards failed twice; the finished ones are kept for the next run."""

    exit_code = 1


#: Opens the engine for a count of pending shards (so no cluster starts when all are finished).
EngineFactory = Callable[[int], AbstractContextManager[Engine]]


def run_shards(fn: Callable[[Any], Arrays], shards: list[Shard], store: Store, engine: EngineFactory,
               progress: Progress | None = None) -> ShardRun:
    """Every shard's result, from ``store`` where finished, else from ``fn`` on the engine that
    ``engine(pending)`` opens; each new result is saved as soon as it arrives."""
    out = ShardRun()
    total = sum(s.units for s in shards)
    done = 0
    pending = {}
    units = {s.key: s.units for s in shards}
    for s in shards:
        if store.has(s.key):
            out.results[s.key] = store.load(s.key)
            out.reused += 1
            done += s.units
        else:
            pending[s.key] = s.task
    if progress:
        progress(done, total)
    if not pending:
        return out
    with engine(len(pending)) as eng:
        for outcome in eng.run(fn, pending):
            if outcome.error is not None:
                out.failed[outcome.key] = outcome.error
            else:
                store.save(outcome.key, outcome.result)
                out.results[outcome.key] = outcome.result
            done += units[outcome.key]
            if progress:
                progress(done, total)
    return out


#: A failure message names this many shards (the first by key) with their errors, then a count.
NAMED = 3
#: ... each error cut to this many characters (Dask's KilledWorker message alone is ~400).
ERROR_CHARS = 160


def _short(error: str) -> str:
    return error if len(error) <= ERROR_CHARS else error[: ERROR_CHARS - 1] + "…"


def require_all(run: ShardRun, what: str) -> None:
    """Raise :class:`ShardsFailed` naming the failed shards and their errors, in one line."""
    if run.failed:
        failed = sorted(run.failed.items())
        lines = "; ".join(f"{k}: {_short(e)}" for k, e in failed[:NAMED])
        if len(failed) > NAMED:
            lines += f"; and {len(failed) - NAMED} more"
        kept = len(run.results)
        raise ShardsFailed(f"{len(run.failed)} {what} shard(s) failed twice ({lines}); the {kept} finished "
                           "shard(s) are kept: run the same command again to retry the rest")
