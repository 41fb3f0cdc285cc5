"""The list of command modules; each has ``register(app: typer.Typer) -> None``."""

from __future__ import annotations

import importlib
from types import ModuleType

#: Module names under brushbot.cli, in help order.
COMMAND_MODULES = [
    "paint_cmd",
    "palette_cmd",
    "render_cmd",
    "train_cmd",
    "mask_cmd",
    "evaluate_cmd",
    "robot_cmd",
]


def modules() -> list[ModuleType]:
    return [importlib.import_module(f"brushbot.cli.{name}") for name in COMMAND_MODULES]
