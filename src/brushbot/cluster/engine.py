"""The engines a run's shards go to: this process, or Dask distributed (optional extra).

Dask rather than Ray: a pure-Python wheel of a few MB (Ray's is ~67 MB with a C++ core and a
GCS/raylet per node), ``import distributed`` in ~0.3 s, a local cluster of worker processes
started in-process in under a second with no daemons left behind, and a scheduler that reruns the
tasks of a worker that died (``allowed-failures``) while ``retries`` reruns a task that raised.
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any, Protocol

from brushbot.cluster.config import INSTALL_HINT, ClusterConfig, cores
from brushbot.cluster.worker import single_threaded
from brushbot.core.errors import InputError

#: A shard may be tried twice: a second exception, or a second worker dying under it, fails it.
TRIES = 2


@dataclass
class Outcome:
    key: str
    result: Any = None
    error: str | None = None  #: one line, when the shard failed every try


def one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


class Engine(Protocol):
    workers: int
    where: str  #: for the user: "this process", "2 local workers", "tcp://…"

    def run(self, fn: Callable[[Any], Any], tasks: dict[str, Any]) -> Iterator[Outcome]:
        """``fn(task)`` for every task, each outcome as soon as it is known (any order)."""
        ...


class SerialEngine:
    """Shards one after another in this process (as brushbot ran before it had workers)."""

    workers = 1
    where = "this process"

    def run(self, fn: Callable[[Any], Any], tasks: dict[str, Any]) -> Iterator[Outcome]:
        for key, task in tasks.items():
            error = None
            for _ in range(TRIES):
                try:
                    result = fn(task)
                except Exception as exc:  # a shard's failure is reported, the run goes on
                    error = one_line(exc)
                else:
                    yield Outcome(key, result)
                    break
            else:
                yield Outcome(key, error=error)


class DaskEngine:
    """Shards as tasks of a Dask client (a local cluster or a remote scheduler)."""

    def __init__(self, client: Any, where: str) -> None:
        self.client = client
        self.where = where

    @property
    def workers(self) -> int:
        return max(len(self.client.scheduler_info(n_workers=-1).get("workers", {})), 1)

    def run(self, fn: Callable[[Any], Any], tasks: dict[str, Any]) -> Iterator[Outcome]:
        from distributed import as_completed

        futures = {self.client.submit(single_threaded, fn, task, key=key, pure=False, retries=TRIES - 1): key
                   for key, task in tasks.items()}
        try:
            for fut in as_completed(futures):
                key = futures[fut]
                if fut.status == "error":
                    yield Outcome(key, error=one_line(fut.exception()))
                else:
                    yield Outcome(key, fut.result())
                fut.release()
        finally:
            for fut in futures:
                fut.cancel()


def engine_installed() -> bool:
    try:
        import distributed  # noqa: F401
    except ImportError:
        return False
    return True


def _require_engine(why: str) -> None:
    if not engine_installed():
        raise InputError(f"{why} needs Dask distributed, which is not installed: {INSTALL_HINT}")


@contextlib.contextmanager
def open_engine(cfg: ClusterConfig, shards: int) -> Iterator[Engine]:
    """The engine for ``shards`` pending shards: ``--cluster``/``DASK_SCHEDULER_ADDRESS``'s
    cluster; else a local cluster of ``--workers`` (default: all cores, no more than there are
    shards); this process when that is one worker or the engine is not installed and none was
    asked for."""
    address = cfg.address() if (cfg.cluster or engine_installed()) else None
    if address:
        _require_engine("--cluster")
        from distributed import Client

        try:
            client = Client(address, timeout="20s")
        except OSError as exc:
            raise InputError(f"cannot reach the Dask scheduler at {address}: {one_line(exc)}") from exc
        with client:
            yield DaskEngine(client, address)
        return
    if cfg.workers is not None and cfg.workers > 1:
        _require_engine(f"--workers {cfg.workers}")
    want = cfg.workers if cfg.workers is not None else (cores() if engine_installed() else 1)
    n = max(1, min(want, shards))
    if n == 1:
        yield SerialEngine()
        return
    with local_cluster(n) as client:
        yield DaskEngine(client, f"{n} local workers")


@contextlib.contextmanager
def local_cluster(n: int) -> Iterator[Any]:
    """A Dask cluster of ``n`` single-threaded worker processes (each restarted by its nanny if
    it dies), its scheduler inside this process; quiet unless something fails. The workers'
    statistical profiler (a thread walking the task's stack every 10 ms, for the dashboard this
    cluster does not serve) is off: one pair of l1 shards run at once took 10.2 s without it
    against 11.3 s with it."""
    import dask
    from distributed import Client, LocalCluster

    with dask.config.set({"distributed.scheduler.allowed-failures": TRIES - 1,
                          "distributed.worker.profile.enabled": False}):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=logging.ERROR)
        try:
            with Client(cluster) as client:
                yield client
        finally:
            cluster.close()


def serial(_pending: int = 0) -> contextlib.AbstractContextManager[Engine]:
    """An engine factory for :func:`~brushbot.cluster.run.run_shards` that runs in this process."""
    return contextlib.nullcontext(SerialEngine())


def engine_for(cfg: ClusterConfig) -> Callable[[int], contextlib.AbstractContextManager[Engine]]:
    """An engine factory for ``cfg`` (see :func:`open_engine`)."""
    return lambda pending: open_engine(cfg, pending)
