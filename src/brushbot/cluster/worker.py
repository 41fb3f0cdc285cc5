"""What a shard does first on a worker: one compute thread, and freed memory kept for reuse.

Dask's nanny starts workers with ``MALLOC_TRIM_THRESHOLD_=65536``; setting that variable turns off
glibc's sliding mmap threshold, so every tensor over 128 kB is a fresh ``mmap`` whose pages fault
in on first touch. A painting shard allocates such tensors by the thousand: measured on one
l1-policy shard (2 faces × 300 strokes), 1.1 M page faults and 2.7 s of system time in a worker
against 20 k and 0.1 s in a plain process, 6.2 s against 3.7 s of wall time. Raising the two
thresholds back at the start of each shard gives the plain process's figures (3.3 s, 14 k faults).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
from collections.abc import Callable
from typing import Any

#: glibc's ``mallopt`` parameters and the values used: the largest mmap threshold glibc accepts
#: on 64-bit (32 MiB) and a trim threshold above any one shard's working set.
M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
MMAP_THRESHOLD, TRIM_THRESHOLD = 32 << 20, 1 << 30


@functools.lru_cache(maxsize=1)
def keep_freed_memory() -> bool:
    """Let glibc keep freed blocks for reuse (once per process); False where libc is not glibc."""
    name = ctypes.util.find_library("c")
    try:
        mallopt = ctypes.CDLL(name).mallopt if name else None
    except (OSError, AttributeError):
        return False
    if mallopt is None:
        return False
    return bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD)) and bool(mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD))


def single_threaded(fn: Callable[[Any], Any], task: Any) -> Any:
    """Runs on a worker: one torch/OpenCV thread per task, so N workers use N cores, not N²."""
    import cv2
    import torch

    keep_freed_memory()
    torch.set_num_threads(1)
    cv2.setNumThreads(1)
    return fn(task)
