"""Device failures get their own exit code (4) so scripts can tell a cable problem from bad input."""

from __future__ import annotations

from brushbot.core.errors import BrushbotError


class DeviceError(BrushbotError):
    """The arm or its port misbehaved: no such port, busy, no handshake, wrong firmware, lost link."""

    exit_code = 4


class UnreachableError(BrushbotError):
    """Some planned points lie outside what the arm can reach with the current calibration."""

    exit_code = 2


class JobError(BrushbotError):
    """A saved job cannot be resumed as it is (strokes or calibration changed, no job saved)."""

    exit_code = 2


class BoardReset(DeviceError):
    """The board sent its boot banner mid-job: it reset (power dip, USB glitch, DTR)."""


class LinkLost(DeviceError):
    """The port vanished or stopped answering mid-job."""
