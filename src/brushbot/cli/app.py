"""The `brushbot` command: a thin typer shell over the library layers.

Exit codes (documented in the README): 0 success, 1 unexpected failure, 2 bad input (unreadable
file, bad option), 3 malformed brushbot file, 4 device/port problem, 130 interrupted.
"""

from __future__ import annotations

import sys

import typer

from brushbot import __version__
from brushbot.cli.errors import run_guarded
from brushbot.cli.startup import exit_now

app = typer.Typer(
    name="brushbot",
    help="Turn a photo into human-like brush strokes and paint them: on screen, as GIF/SVG, or with a robot arm.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"brushbot {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                 help="Show the version and exit."),
) -> None:
    """brushbot: photo → brush-stroke plan → painting."""


_registered: set[str] = set()


def get_app(command: str | None = None) -> typer.Typer:
    """The app with every command module attached (each exposes ``register(app)``), or only
    ``command``'s when it is one: the others' imports are 0.18 s of start-up (measured) that
    one command does not need."""
    from brushbot.cli import commands

    for module in commands.modules(command):
        if module.__name__ not in _registered:
            module.register(app)
            _registered.add(module.__name__)
    return app


def main() -> None:
    command = next((arg for arg in sys.argv[1:] if not arg.startswith("-")), None)
    exit_now(run_guarded(get_app(command)))
