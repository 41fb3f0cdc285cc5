"""Shared rich helpers for the commands: consoles, progress bars, colour swatches."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.text import Text

console = Console(stderr=True)
out = Console()


@contextlib.contextmanager
def progress_bar(description: str, total: int | None = None, disable: bool = False) -> Iterator:
    """Yield ``update(done, total)`` driving a rich progress bar on stderr (nothing shown when
    ``disable``)."""
    with Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), TimeRemainingColumn(), console=console, transient=False,
                  disable=disable) as prog:
        task = prog.add_task(description, total=total)

        def update(done: int, total_: int | None = None, description: str | None = None) -> None:
            kw = {}
            if description:
                kw["description"] = description
            prog.update(task, completed=done, total=total_ if total_ is not None else total, **kw)

        yield update


def swatch(hex_colour: str, width: int = 6) -> Text:
    return Text(" " * width, style=f"on {hex_colour}")
