"""A command's options generated from config dataclasses: one ``--field-name`` per field, with the
field's default, type, bounds and help line (``learning/config.py``), so no default is written twice."""

from __future__ import annotations

import dataclasses
import inspect
import typing
from collections.abc import Callable

import typer

F = typing.TypeVar("F", bound=Callable[..., None])


def cli_fields(config: type) -> list[dataclasses.Field]:
    """The fields of a config dataclass that are command-line options."""
    return [f for f in dataclasses.fields(config) if f.metadata.get("cli", True)]


def options_from(*configs: type) -> Callable[[F], F]:
    """Give a typer command (taking ``**options``) one option per field of ``configs``."""
    params = []
    for config in configs:
        hints = typing.get_type_hints(config)
        for f in cli_fields(config):
            meta = f.metadata
            default = ... if f.default is dataclasses.MISSING else f.default
            opt = typer.Option(default, f"--{f.name.replace('_', '-')}", *meta["flags"], help=meta["help"],
                               min=meta["min"], max=meta["max"], show_default=default is not None)
            params.append(inspect.Parameter(f.name, inspect.Parameter.KEYWORD_ONLY, default=opt,
                                            annotation=hints[f.name]))

    def wrap(fn: F) -> F:
        fn.__signature__ = inspect.Signature(params)  # type: ignore[attr-defined]
        return fn

    return wrap


def split_options(options: dict, *configs: type) -> list:
    """``options`` (as the command received them) as one instance of each config."""
    return [config(**{f.name: options[f.name] for f in cli_fields(config)}) for config in configs]


def field_option(config: type, name: str) -> typer.models.OptionInfo:
    """One field of ``config`` as a typer option, for a command whose other options are written out."""
    f = next(f for f in cli_fields(config) if f.name == name)
    meta = f.metadata
    default = None if f.default is dataclasses.MISSING else f.default
    return typer.Option(default, f"--{f.name.replace('_', '-')}", *meta["flags"], help=meta["help"],
                        min=meta["min"], max=meta["max"], show_default=default is not None)
