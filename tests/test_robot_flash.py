"""The prebuilt firmware in the package and `brushbot robot flash` (avrdude)."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest
from typer.testing import CliRunner

from brushbot.robot import flash
from brushbot.robot.errors import DeviceError
from test_robot_sim import _app

ROOT = Path(__file__).resolve().parents[1]


def test_the_bundled_hex_is_the_firmware_built_from_these_sources(tmp_path: Path) -> None:
    hex_path = flash.firmware_hex()
    assert hex_path.is_file() and hex_path.read_text().startswith(":")
    assert '"robot/firmware/*.hex"' in (ROOT / "pyproject.toml").read_text()  # it goes into the wheel
    if not shutil.which("avr-gcc"):
        pytest.skip("avr-gcc not installed: cannot rebuild the firmware to compare")
    out = f"{tmp_path}/brushbot-braccio.hex"
    r = subprocess.run(["make", "-s", "-C", str(flash.FIRMWARE), f"BUILD={tmp_path}", out],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "brushbot-braccio.hex").read_bytes() == hex_path.read_bytes(), (
        "firmware sources changed: rebuild and copy build/brushbot-braccio.hex next to them")


def test_flash_runs_avrdude_with_the_bundled_hex(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    log = tmp_path / "args"
    fake = tmp_path / "avrdude"
    fake.write_text(f"#!/bin/sh\necho \"$@\" > {log}\n")
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", f"{tmp_path}{os.pathsep}{os.environ['PATH']}")
    r = CliRunner().invoke(_app(), ["robot", "flash", "--port", "/dev/ttyACM0"])
    assert r.exit_code == 0, r.output
    args = log.read_text().split()
    assert args[:8] == ["-p", "atmega328p", "-c", "arduino", "-P", "/dev/ttyACM0", "-b", "115200"]
    assert args[-1] == f"flash:w:{flash.firmware_hex()}:i"
    r = CliRunner().invoke(_app(), ["robot", "flash", "--port", "/dev/ttyUSB0", "--print"])
    assert r.exit_code == 0 and "avrdude -p atmega328p" in r.output
    fake.write_text("#!/bin/sh\necho 'avrdude: ser_open(): cannot open device' >&2\nexit 1\n")
    with pytest.raises(DeviceError, match="avrdude could not flash /dev/ttyACM0: avrdude: ser_open"):
        flash.flash("/dev/ttyACM0")
    monkeypatch.setenv("PATH", str(tmp_path / "nothing"))
    with pytest.raises(DeviceError, match="avrdude is not installed"):
        flash.flash("/dev/ttyACM0")
