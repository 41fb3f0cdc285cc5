"""How the `brushbot` command ends: without tearing torch down.

Once torch is loaded, the interpreter's teardown takes 0.5-0.7 s (``python -c 'import torch'``
2.9 s; 2.3 s ending with ``os._exit``; measured on a 2-core CPU) — a tenth of a 512-px paint — and
frees nothing the OS does not.
"""

from __future__ import annotations

import os
import sys
import threading


def exit_now(code: int) -> None:
    """End the process with ``code`` at once. Every output is already written and closed
    (atomically) when a command returns; stdout and stderr are flushed here. Should another
    thread still be running, the normal exit waits for it."""
    if threading.active_count() > 1:
        sys.exit(code)
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe: nothing more can reach it
            pass
    os._exit(code)
