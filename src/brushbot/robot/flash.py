"""Putting the firmware on the Uno: the prebuilt .hex shipped in the package, written by avrdude
through the Uno's Optiboot bootloader (115200 baud), so pip users need no AVR compiler."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

from brushbot.core.errors import InputError
from brushbot.robot.errors import DeviceError

FIRMWARE = Path(__file__).resolve().parent / "firmware"
HEX_NAME = "brushbot-braccio.hex"


def firmware_hex() -> Path:
    """The prebuilt firmware (built from firmware/*.c by ``make -C firmware``, then copied here)."""
    return FIRMWARE / HEX_NAME


def avrdude_command(port: str, hex_path: Path, avrdude: str = "avrdude") -> list[str]:
    return [avrdude, "-p", "atmega328p", "-c", "arduino", "-P", port, "-b", "115200", "-D",
            "-U", f"flash:w:{hex_path}:i"]


def flash(port: str, hex_path: Path | None = None) -> list[str]:
    """Write the firmware; returns the command run. One-line errors for what usually goes wrong."""
    path = Path(hex_path) if hex_path is not None else firmware_hex()
    if not path.is_file():
        raise InputError(f"no such firmware file: {path}")
    exe = shutil.which("avrdude")
    if exe is None:
        raise DeviceError("avrdude is not installed (Debian/Ubuntu: sudo apt-get install avrdude; "
                          "macOS: brew install avrdude)")
    cmd = avrdude_command(port, path, exe)
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        last = next((ln for ln in reversed(r.stderr.strip().splitlines()) if ln.strip()), "no output")
        raise DeviceError(f"avrdude could not flash {port}: {last.strip()} (is it an Uno on that port, "
                          "and no serial monitor open?)")
    return cmd
