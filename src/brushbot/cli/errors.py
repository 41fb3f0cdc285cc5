"""Turning failures into one clear line on stderr and a documented exit code."""

from __future__ import annotations

import sys

import click
import typer

from brushbot.core.errors import BrushbotError

EXIT_INTERRUPTED = 130


def run_guarded(app: typer.Typer, args: list[str] | None = None) -> int:
    """Run the app; expected failures print ``brushbot: error: …`` and never a traceback."""
    try:
        app(args=args, standalone_mode=False)
    except BrushbotError as exc:
        print(f"brushbot: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except click.exceptions.Exit as exc:
        return exc.exit_code
    except click.exceptions.Abort:
        print("brushbot: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except click.ClickException as exc:
        exc.show()
        return 2
    except KeyboardInterrupt:
        print("brushbot: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    return 0
