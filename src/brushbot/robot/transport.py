"""Opening ports: pyserial URLs (``sim://`` included), and one clear line for every way it fails."""

from __future__ import annotations

import errno
from dataclasses import dataclass

import serial
from serial.tools import list_ports

from brushbot.robot.errors import DeviceError
from brushbot.robot.sim import protocol_sim

BAUD = 115200
#: USB vendor ids of Arduino boards and the usual USB-serial chips on clones.
ARDUINO_VIDS = {0x2341: "Arduino", 0x2A03: "Arduino", 0x1A86: "CH340 (Arduino clone)",
                0x0403: "FTDI (Arduino-compatible?)", 0x10C4: "CP210x (Arduino-compatible?)"}


@dataclass(frozen=True)
class PortInfo:
    device: str
    description: str
    vid_pid: str
    hint: str


def ports() -> list[PortInfo]:
    """Serial ports the OS knows, with a hint where the USB ids look like an Arduino."""
    out = []
    for p in sorted(list_ports.comports(), key=lambda p: p.device):
        vid_pid = f"{p.vid:04X}:{p.pid:04X}" if p.vid is not None and p.pid is not None else ""
        hint = ARDUINO_VIDS.get(p.vid or -1, "")
        out.append(PortInfo(p.device, p.description or "", vid_pid, hint))
    return out


def open_port(url: str, baud: int = BAUD, timeout: float = 0.05) -> serial.SerialBase:
    """Open a port or URL; translate OS errors into actionable one-line messages."""
    protocol_sim.install()
    try:
        ser = serial.serial_for_url(url, baudrate=baud, timeout=timeout, write_timeout=2.0,
                                    exclusive=True, do_not_open=True)
    except ValueError as exc:
        raise DeviceError(f"cannot open {url}: {exc}") from None
    try:
        ser.open()
    except serial.SerialException as exc:
        raise DeviceError(describe_open_error(url, exc)) from None
    except OSError as exc:
        raise DeviceError(describe_open_error(url, exc)) from None
    return ser


def describe_open_error(url: str, exc: BaseException) -> str:
    """The message for a failed open, by errno (pyserial keeps it) or by the text of the error."""
    code = getattr(exc, "errno", None)
    text = str(exc)
    if code == errno.ENOENT or "No such file" in text or "FileNotFoundError" in text:
        return f"no such port: {url} (run `brushbot robot ports` to list connected boards)"
    if code == errno.EACCES or "Permission denied" in text:
        return (f"permission denied on {url}: add yourself to the dialout group "
                "(sudo usermod -aG dialout $USER) and log in again")
    if code in (errno.EBUSY, errno.EAGAIN) or "busy" in text.lower() or "exclusively lock" in text:
        return f"port {url} is busy: another program (an Arduino serial monitor?) has it open"
    return f"cannot open {url}: {text}"
