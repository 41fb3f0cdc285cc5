"""pyserial URL handler ``simnet://host:port``: the simulated arm of ``brushbot.robot.sim.server``.

A TCP socket like pyserial's ``socket://``, but it tells the host that moves run in virtual time
(``time_scale`` 0, as ``sim://`` does) and lets the mixing prompt fill the simulated pots.
"""

from __future__ import annotations

from serial.urlhandler import protocol_socket


class Serial(protocol_socket.Serial):
    time_scale = 0.0

    def from_url(self, url: str) -> tuple[str, int]:
        if not url.startswith("simnet://"):
            raise protocol_socket.SerialException(f"expected simnet://host:port, got {url!r}")
        return super().from_url("socket://" + url[len("simnet://"):])

    def fill_pot(self, pot: int, hex_color: str) -> None:
        self.write(f"!fill {pot} {hex_color}\n".encode("ascii"))

    def change_brush(self, brush_mm: float) -> None:
        self.write(f"!brush {brush_mm}\n".encode("ascii"))
