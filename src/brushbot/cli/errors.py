"""Turning failures into one clear line on stderr and a documented exit code."""

from __future__ import annotations

import os
import sys
import traceback

import typer

from brushbot.core.errors import BrushbotError

try:  # newer typer releases carry their own copy of click; older ones use click itself
    from typer._click import exceptions as click_errors
except ImportError:  # pragma: no cover
    from click import exceptions as click_errors  # type: ignore[no-redef]

#: Abort is typer's own in newer typer releases, click's before.
_ABORT = tuple({typer.Abort, getattr(click_errors, "Abort", typer.Abort)})
EXIT_INTERRUPTED = 130
EXIT_BAD_INPUT = 2
EXIT_UNEXPECTED = 1
#: Set to 1 to see the traceback of an unexpected failure (for a bug report).
DEBUG_ENV = "BRUSHBOT_DEBUG"


def _fail(message: str, code: int) -> int:
    print(f"brushbot: error: {message}", file=sys.stderr)
    return code


def _usage_line(exc: click_errors.ClickException) -> str:
    """A usage error as one line, with where to look: ``--reward: 'xx' is not one of …``."""
    text = " ".join(exc.format_message().split())
    ctx = getattr(exc, "ctx", None)
    if isinstance(exc, click_errors.UsageError) and ctx is not None:
        text += f" (see '{ctx.command_path} --help')"
    return text


def run_guarded(app: typer.Typer, args: list[str] | None = None) -> int:
    """Run the app; every failure prints ``brushbot: error: …`` and never a traceback.

    Usage errors (unknown option, a value not among the choices, a number out of range) exit 2;
    everything brushbot raises on purpose is a :class:`BrushbotError` carrying its exit code; an
    OS error on a user's file exits 2 naming the file; anything else is a bug: exit 1 with the
    exception in one line (``BRUSHBOT_DEBUG=1`` shows the traceback).
    """
    try:
        code = app(args=args, prog_name="brushbot", standalone_mode=False)
    except click_errors.NoArgsIsHelpError as exc:  # bare `brushbot`: its help, as --help shows it
        if exc.ctx is not None:
            typer.echo(exc.ctx.get_help())
        return 0
    except click_errors.ClickException as exc:
        return _fail(_usage_line(exc), exc.exit_code)
    except _ABORT:
        print("brushbot: aborted", file=sys.stderr)
        return EXIT_UNEXPECTED
    except SystemExit as exc:
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else 1)
    except BrushbotError as exc:
        return _fail(str(exc), exc.exit_code)
    except KeyboardInterrupt:
        print("brushbot: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        return _fail(f"{where}{exc.strerror or exc}", EXIT_BAD_INPUT)
    except Exception as exc:  # a bug: one line, the traceback on request
        if os.environ.get(DEBUG_ENV):
            traceback.print_exc()
        return _fail(f"unexpected {type(exc).__name__}: {exc} (set {DEBUG_ENV}=1 for the traceback)",
                     EXIT_UNEXPECTED)
    return code if isinstance(code, int) else 0
