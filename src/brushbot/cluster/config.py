"""Where a sharded command runs: this process, a local cluster on all cores, or a cluster."""

from __future__ import annotations

import os
from dataclasses import dataclass

from brushbot.core.errors import InputError
from brushbot.core.options import option

#: Dask's own variable for a scheduler's address; a command run with it set uses that cluster.
ADDRESS_ENV = "DASK_SCHEDULER_ADDRESS"
INSTALL_HINT = "pip install 'brushbot[cluster]'"


def cores() -> int:
    """The cores this process may use (its affinity, not the machine's count)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - macOS, Windows
        return os.cpu_count() or 1


@dataclass(frozen=True)
class ClusterConfig:
    """How a sharded command (``evaluate``, ``distill``) spreads its shards."""

    workers: int | None = option(None, "Worker processes on this machine, one torch thread each (1: in this "
                                        "process) [default: all cores, with the cluster extra installed].", min=1)
    cluster: str | None = option(None, "Run on the Dask cluster whose scheduler is at this address "
                                        f"(e.g. tcp://head:8786; or set {ADDRESS_ENV}).")

    def __post_init__(self) -> None:
        if self.workers is not None and self.cluster:
            raise InputError("give --workers (a cluster on this machine) or --cluster ADDRESS, not both")

    def address(self) -> str | None:
        """The cluster to connect to: ``--cluster``, else Dask's own variable."""
        return self.cluster or os.environ.get(ADDRESS_ENV) or None
