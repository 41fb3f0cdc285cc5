"""Options as dataclass fields: each field carries the help line (and bounds, flags, choices) its
command-line option gets, so a default and its help are written once, in the library that uses
them; ``cli/config_options.py`` turns the fields into a command's options. A field with
``metadata={"cli": False}`` is no option (an object, not a value one types)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import field
from typing import Any

#: Help panels of ``brushbot paint`` beside its main options.
SIZES = "Sizes and tiles"
EXPERT = "Expert: greedy and policy planners"

#: Choices: a fixed tuple, or a function that names them when the command's help or parsing asks
#: (a registry that imports torch is then loaded only by the command that needs it).
Choices = tuple[str, ...] | Callable[[], tuple[str, ...]]


def option(default: Any, help: str, *, flags: tuple[str, ...] = (), min: float | None = None,
           max: float | None = None, metavar: str | None = None, panel: str | None = None,
           shown: str | None = None, choices: Choices | None = None) -> Any:
    """A field with its CLI option: ``flags`` (extra names such as ``-n``), bounds, ``metavar``,
    the help ``panel`` it is listed under, ``shown``: the default as the help states it when the
    field's own is None (decided later, e.g. per planner), ``choices``: the values it accepts."""
    return field(default=default, metadata={"help": help, "flags": flags, "min": min, "max": max,
                                            "metavar": metavar, "panel": panel, "shown": shown,
                                            "choices": choices})


def required(help: str, *, flags: tuple[str, ...] = (), metavar: str | None = None) -> Any:
    """A field with no default: its CLI option must be given."""
    return field(metadata={"help": help, "flags": flags, "min": None, "max": None, "metavar": metavar})

