"""One exception family so the CLI can turn any expected failure into a one-line message."""


class BrushbotError(Exception):
    """An expected, user-facing failure (bad input, missing file, ...).

    ``exit_code`` lets the CLI map families of failures to documented exit codes.
    """

    exit_code = 1


class InputError(BrushbotError):
    """The user gave us something we cannot read (missing, corrupt, wrong kind)."""

    exit_code = 2


class FormatError(BrushbotError):
    """A strokes.json (or other brushbot file) is malformed or of an unknown version."""

    exit_code = 3
