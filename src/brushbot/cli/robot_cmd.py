"""`brushbot robot …`: paint a strokes plan with a TinkerKit Braccio (or the sim:// simulator).

The group and its two set-up commands (ports, flash); each other command lives in its own module.
"""

from __future__ import annotations

from pathlib import Path

import typer
from rich.table import Table

from brushbot.cli.robot_calibrate import calibrate_cmd
from brushbot.cli.robot_camera import markers_cmd, stroke_test_cmd
from brushbot.cli.robot_console import console
from brushbot.cli.robot_estimate import estimate_cmd
from brushbot.cli.robot_run import resume_cmd, run_cmd

robot_app = typer.Typer(help="Paint with a TinkerKit Braccio robot arm (or the simulator: --port sim://).",
                        no_args_is_help=True)


def register(app: typer.Typer) -> None:
    app.add_typer(robot_app, name="robot")


# --- ports ---------------------------------------------------------------------------------------
def ports_cmd() -> None:
    """List serial ports, with VID:PID and a hint where the board looks like an Arduino."""
    from brushbot.robot.transport import ports

    found = ports()
    if not found:
        console.print("no serial ports found (is the arm plugged in? the simulator is --port sim://)")
        return
    t = Table("port", "VID:PID", "description", "hint")
    for p in found:
        t.add_row(p.device, p.vid_pid, p.description, p.hint)
    console.print(t)


# --- flash ---------------------------------------------------------------------------------------
def flash_cmd(
    port: str = typer.Option(..., "--port", help="The Uno's serial port (see `brushbot robot ports`)."),
    hex_file: Path | None = typer.Option(None, "--hex", help="Firmware to write (default: the bundled one)."),
    print_only: bool = typer.Option(False, "--print", help="Print the avrdude command; write nothing."),
) -> None:
    """Write the brushbot firmware to the Uno with avrdude (the prebuilt .hex in the package)."""
    from brushbot.robot import flash

    path = hex_file or flash.firmware_hex()
    if print_only:
        console.print(" ".join(flash.avrdude_command(port, path)), soft_wrap=True)
        return
    flash.flash(port, path)
    console.print(f"flashed {path.name} to {port}; check it with `brushbot robot calibrate --port {port}`")


for name, command in (("markers", markers_cmd), ("stroke-test", stroke_test_cmd), ("ports", ports_cmd),
                      ("flash", flash_cmd), ("estimate", estimate_cmd), ("run", run_cmd), ("resume", resume_cmd),
                      ("calibrate", calibrate_cmd)):
    robot_app.command(name)(command)
