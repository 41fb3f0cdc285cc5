"""Where photos come from: a webcam by index (``0``), a stream or file URL OpenCV opens, or
``simcam://NAME``, the simulated webcam looking at the sheet of the simulated arm ``sim://NAME``."""

from __future__ import annotations

import urllib.parse
from collections.abc import Callable

import cv2
import numpy as np

from brushbot.robot.errors import DeviceError

#: Frames read and dropped before each photo, so a webcam's exposure and focus settle.
SETTLE_FRAMES = 5

Camera = Callable[[], np.ndarray]  #: takes one photo (BGR uint8)


def open_camera(spec: str) -> Camera:
    """A function that takes a photo each call; a camera that cannot be opened fails here."""
    if spec.startswith("simcam://"):
        return _sim_camera(spec)
    cap = cv2.VideoCapture(int(spec) if spec.isdigit() else spec)
    if not cap.isOpened():
        raise DeviceError(f"camera {spec}: cannot be opened (a webcam's index such as 0, or a stream URL)")

    def take() -> np.ndarray:
        for _ in range(SETTLE_FRAMES):
            cap.grab()
        ok, frame = cap.read()
        if not ok or frame is None:
            raise DeviceError(f"camera {spec}: no picture came (unplugged?)")
        return frame

    return take


def _sim_camera(spec: str) -> Camera:
    from brushbot.robot.sim import camera as simcam
    from brushbot.robot.sim import protocol_sim

    parts = urllib.parse.urlsplit(spec)
    name = parts.netloc or parts.path.strip("/") or "default"
    shots = [0]

    def take() -> np.ndarray:
        try:
            world = protocol_sim.entry(name)["world"]
        except KeyError:
            raise DeviceError(f"camera {spec}: no simulated arm sim://{name} in this process") from None
        shots[0] += 1
        return simcam.photograph(world, shot=shots[0])

    return take
