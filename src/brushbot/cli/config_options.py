"""A command's options generated from config dataclasses: one ``--field-name`` per field, with the
field's default, type, bounds, choices and help line (``core/options.py``), so no default or help
is written twice and a new field is a new option with no edit here."""

from __future__ import annotations

import dataclasses
import inspect
import sys
import typing
from collections.abc import Callable
from typing import Any

import click
import typer
from typer.core import TyperCommand

from brushbot.core.options import Choices

F = typing.TypeVar("F", bound=Callable[..., None])


def cli_fields(config: type) -> list[dataclasses.Field]:
    """The fields of a config dataclass that are command-line options."""
    return [f for f in dataclasses.fields(config) if f.metadata.get("cli", True)]


def _field_type(config: type, f: dataclasses.Field) -> Any:
    """A field's annotation, resolved in its module (only the option fields': others may name
    types imported for type checking alone)."""
    if not isinstance(f.type, str):
        return f.type
    return eval(f.type, vars(sys.modules[config.__module__]))  # noqa: S307 - the library's own annotation


def _shown(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def _option(config: type, f: dataclasses.Field, given_only: bool) -> inspect.Parameter:
    """One field as a typer option. ``given_only``: the option's default is None (the command
    passes on only what the user gave, the library fills in the rest) and the help shows the
    field's default."""
    meta, kind = f.metadata, _field_type(config, f)
    default = ... if f.default is dataclasses.MISSING else f.default
    flag = kind is bool
    show: bool | str = default is not None
    if given_only and not flag and default is not ...:
        show = meta.get("shown") or (default is not None and _shown(default))
        default = None
    elif meta.get("shown"):
        show = meta["shown"]
    choices = meta.get("choices")
    opt = typer.Option(default, f"--{f.name.replace('_', '-')}", *meta.get("flags", ()), help=meta.get("help"),
                       min=meta.get("min"), max=meta.get("max"), show_default=show,
                       metavar="" if flag else meta.get("metavar"), rich_help_panel=meta.get("panel"),
                       callback=None if choices is None else _checker(f.name.replace("_", "-"), choices))
    return inspect.Parameter(f.name, inspect.Parameter.KEYWORD_ONLY, default=opt, annotation=kind)


def _names(choices: Choices) -> tuple[str, ...]:
    return tuple(choices() if callable(choices) else choices)


def _checker(name: str, choices: Choices) -> Callable[[Any], Any]:
    """Refuses a value that is none of ``choices`` (named only when a value is given)."""
    def check(value: Any) -> Any:
        if value is not None and value not in _names(choices):
            listed = ", ".join(repr(c) for c in _names(choices))
            raise typer.BadParameter(f"{value!r} is not one of {listed}.", param_hint=f"'--{name}'")
        return value

    return check


def config_command(fn: Callable[..., None]) -> type[TyperCommand]:
    """The command class of a command built by :func:`options_from`: the help shows the values
    of an option whose field names choices, looked up only when the help or a value needs them
    (a registry that imports torch is then not loaded to list the commands)."""
    lazy: dict[str, Choices] = getattr(fn, "choices", {})

    class ConfigCommand(TyperCommand):
        def get_params(self, ctx: click.Context) -> list[click.Parameter]:
            for param in self.params:
                if param.name in lazy and param.metavar is None:
                    param.metavar = "<" + "|".join(_names(lazy[param.name])) + ">"
            return super().get_params(ctx)

    return ConfigCommand


def options_from(*configs: type, given_only: bool = False) -> Callable[[F], F]:
    """Give a typer command (taking ``**options``) one option per field of ``configs``, after its
    own arguments and before its own options (those of the command alone: how it prints). Register
    it with ``cls=config_command(fn)`` when a field names choices."""
    generated = [_option(config, f, given_only) for config in configs for f in cli_fields(config)]
    choices = {f.name: f.metadata["choices"] for config in configs for f in cli_fields(config)
               if f.metadata.get("choices") is not None}

    def wrap(fn: F) -> F:
        own = [p.replace(kind=inspect.Parameter.KEYWORD_ONLY) for p in inspect.signature(fn).parameters.values()
               if p.kind is not inspect.Parameter.VAR_KEYWORD]
        arguments = [p for p in own if isinstance(p.default, typer.models.ArgumentInfo)]
        rest = [p for p in own if p not in arguments]
        fn.__signature__ = inspect.Signature(arguments + generated + rest)  # type: ignore[attr-defined]
        fn.choices = choices  # type: ignore[attr-defined]
        return fn

    return wrap


def given(options: dict[str, Any]) -> dict[str, Any]:
    """The options the user gave (for :func:`options_from` with ``given_only``)."""
    return {k: v for k, v in options.items() if v is not None and v is not False}


def split_options(options: dict, *configs: type) -> list:
    """``options`` (as the command received them) as one instance of each config."""
    return [config(**{f.name: options[f.name] for f in cli_fields(config)}) for config in configs]


def field_option(config: type, name: str) -> typer.models.OptionInfo:
    """One field of ``config`` as a typer option, for a command whose other options are written out."""
    f = next(f for f in cli_fields(config) if f.name == name)
    return _option(config, f, given_only=False).default
