"""The command modules; each has ``register(app: typer.Typer) -> None``."""

from __future__ import annotations

import importlib
from types import ModuleType

#: Command name → its module under brushbot.cli, in help order.
COMMANDS = {
    "paint": "paint_cmd",
    "palette": "palette_cmd",
    "render": "render_cmd",
    "train": "train_cmd",
    "distill": "distill_cmd",
    "mask": "mask_cmd",
    "evaluate": "evaluate_cmd",
    "robot": "robot_cmd",
}
COMMAND_MODULES = list(COMMANDS.values())


def modules(command: str | None = None) -> list[ModuleType]:
    """The module of ``command``, or all of them (no command, or one this list does not know)."""
    names = [COMMANDS[command]] if command in COMMANDS else COMMAND_MODULES
    return [importlib.import_module(f"brushbot.cli.{name}") for name in names]
