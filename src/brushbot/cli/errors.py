"""Turning failures into one clear line on stderr and a documented exit code."""

from __future__ import annotations

import sys

import typer

from brushbot.core.errors import BrushbotError

EXIT_INTERRUPTED = 130


def run_guarded(app: typer.Typer, args: list[str] | None = None) -> int:
    """Run the app; expected failures print ``brushbot: error: …`` and never a traceback.

    Typer itself reports usage errors (exit 2); everything brushbot raises on purpose is a
    :class:`BrushbotError` carrying its exit code.
    """
    try:
        app(args=args, prog_name="brushbot")
    except SystemExit as exc:
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else 1)
    except BrushbotError as exc:
        print(f"brushbot: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("brushbot: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    return 0
