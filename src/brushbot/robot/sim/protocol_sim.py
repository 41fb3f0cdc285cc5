"""pyserial URL handler: ``serial.serial_for_url("sim://name?…")`` opens a simulated Braccio.

Register with ``brushbot.robot.sim.protocol_sim.install()`` (the transport does it). Options:
``png=PATH`` (where the sheet is saved at every brush lift and on close; an existing PNG is painted on),
``pots=#hex,#hex…`` (paint in each pot), ``px_per_mm``, ``brush_mm``, ``reset_on_open=0|1``
(an Uno resets when the port opens; default 1), the fault options of :class:`Faults`, and the
arm's build: ``cal=PATH`` (default: the user's saved calibration, so the simulated sheet and
pots are where the user marked them) and the error model of :class:`ArmErrors` (``errors=typical``
or ``errors=unmodelled``, ``gain=``, ``offset=``, ``tool_err=``, ``backlash=``, ``links=``, ``sag=``);
``paint=real`` lays paint through :class:`PaintModel` (width from press depth, thinning, skipping).
The wire is modelled in virtual time (:class:`LinkClock`, ``entry(name)["link"]``): a host that
waits for each reply before sending the next move makes the board idle a round trip per move.
Worlds live per name for the life of the process, so a test can reconnect to the same sheet.
"""

from __future__ import annotations

import time
import urllib.parse

import serial
from serial.serialutil import PortNotOpenError, SerialBase, SerialException

from brushbot.robot.sim.arm_errors import ArmErrors
from brushbot.robot.sim.device import Firmware
from brushbot.robot.sim.faults import Faults
from brushbot.robot.sim.link_clock import LinkClock
from brushbot.robot.sim.paint_model import PaintModel
from brushbot.robot.sim.world import World

#: A move that has waited this long (wall seconds) for its successor from a host polling without
#: a timeout (the simnet server) gets none in time: the host is waiting for a reply.
LATE_S = 0.03
#: name → (world, faults, firmware or None, options)
_REGISTRY: dict[str, dict] = {}


def install() -> None:
    if "brushbot.robot.sim" not in serial.protocol_handler_packages:
        serial.protocol_handler_packages.append("brushbot.robot.sim")


def register(name: str, world: World, faults: Faults | None = None, reset_on_open: bool = True) -> None:
    """Put a prepared world behind ``sim://name`` (tests use this to inspect it afterwards)."""
    _REGISTRY[name] = {"world": world, "faults": faults or Faults(), "fw": None, "moves": 0,
                       "reset_on_open": reset_on_open, "link": LinkClock()}


def entry(name: str) -> dict:
    return _REGISTRY[name]


def forget(name: str) -> None:
    _REGISTRY.pop(name, None)


def _world_from_query(q: dict[str, list[str]]) -> World:
    from brushbot.robot import calibration as calib

    cal = calib.load(q["cal"][0] if "cal" in q else None)
    kw: dict = {"cal": cal, "errors": ArmErrors.from_query(q), "brush_mm": cal.brush_mm}
    if "png" in q:
        kw["png"] = q["png"][0]
    if "pots" in q:
        kw["pot_colors"] = [("#" + c.lstrip("#")) for c in q["pots"][0].split(",") if c]
    for k in ("px_per_mm", "brush_mm", "capacity_mm"):
        if k in q:
            kw[k] = float(q[k][0])
    if q.get("paint", [""])[0] == "real":
        kw["paint_model"] = PaintModel()
    return World(**kw)


class Serial(SerialBase):
    """A port whose far end is :class:`Firmware` moving a :class:`World` in virtual time."""

    #: The arm moves in virtual time: the host need not wait for moves to finish.
    time_scale = 0.0

    def open(self) -> None:
        if self.is_open:
            raise SerialException("Port is already open.")
        if self._port is None:
            raise SerialException("Port must be configured before it can be used.")
        parts = urllib.parse.urlsplit(self._port)
        if parts.scheme != "sim":
            raise SerialException(f"expected sim://name?options, got {self._port!r}")
        q = urllib.parse.parse_qs(parts.query)
        name = parts.netloc or parts.path.strip("/") or "default"
        if name not in _REGISTRY:
            register(name, _world_from_query(q), Faults.from_query(q),
                     reset_on_open=q.get("reset_on_open", ["1"])[0] != "0")
        self.entry = _REGISTRY[name]
        self.name = name
        self._out = bytearray()
        self.entry["link"].dropped()  # what the last connection left unread is gone
        self._pending: list[tuple[float, bytes]] = []
        self._queued_at = 0.0  # wall time the move waiting for its successor arrived
        self._dead = False
        self._deaf = False
        fw: Firmware | None = self.entry["fw"]
        if fw is None:
            fw = self.entry["fw"] = Firmware(self.entry["world"], self._emit)
        else:
            fw.flush()  # the board ran what it had queued while nobody listened
            fw.emit = self._emit
            if self.entry["reset_on_open"]:
                fw.reset()
        fw.arrived = self.entry["link"].move_arrived
        self.is_open = True

    def close(self) -> None:
        if self.is_open:
            self.is_open = False
            self.entry["fw"].flush()
            self.entry["world"].save()
        super().close()

    def fill_pot(self, pot: int, hex_color: str) -> None:
        """The simulated human mixes a paint and puts it in a pot (called by the mixing prompt)."""
        colors = self.entry["world"].pot_colors
        while len(colors) <= pot:
            colors.append("#000000")
        colors[pot] = hex_color

    def change_brush(self, brush_mm: float) -> None:
        """The simulated human puts the next brush of the set in the holder (the brush prompt)."""
        world = self.entry["world"]
        world.brush_mm = float(brush_mm)
        world.paint, world.left_mm = None, 0.0  # a fresh brush carries no paint

    def _reconfigure_port(self) -> None:
        pass

    # --- the far end ---------------------------------------------------------------------------
    def _put(self, line: bytes) -> None:
        """A line into the host's input buffer, stamped with the board time it left at."""
        self._out += line
        self.entry["link"].emitted(len(line), getattr(self.entry["fw"], "skew", 0.0))

    def _emit(self, text: str) -> None:
        """A line from the firmware, passed through the fault injector."""
        f: Faults = self.entry["faults"]
        line = text.encode("ascii") + b"\n"
        is_reply = text.startswith(("ok ", "err "))
        if is_reply and f.hit(f.drop):
            return
        if is_reply and f.hit(f.garbage):
            line = f.corrupt(line[:-1]) + b"\n"
        if f.hit(f.noise):
            self._put(f.corrupt(b"noise!!") + b"\n")
        if is_reply and f.hit(f.latency):
            self._pending.append((time.monotonic() + f.latency_s, line))
            return
        self._put(line)

    def _before_line(self, line: bytes) -> bool:
        """Decide the fate of one command line before the firmware sees it."""
        f: Faults = self.entry["faults"]
        if self._deaf or f.hit(f.drop_cmd):
            return False
        parts = line.split()
        fw: Firmware = self.entry["fw"]
        if len(parts) >= 2 and parts[1] == b"M" and parts[0].isdigit() and int(parts[0]) != fw.last_done \
                and not fw.held:
            self.entry["moves"] += 1
            n = self.entry["moves"]
            if n in f.reset:
                try:
                    fw._move(int(parts[0]), [a.decode() for a in parts[2:]], fraction=0.5)
                except ValueError:
                    pass
                fw.reset()
                # Lines the host sent ahead reached the board before it reset and died with it;
                # nothing more arrives until the host has heard the banner (virtual time).
                self._deaf = True
                return False
            if n in f.disconnect:
                fw.line(line.rstrip(b"\r"))
                self._pull_cable()
                return False
        return True

    def _pull_cable(self) -> None:
        self.entry["fw"].flush()  # the board runs on; its replies go nowhere
        self._dead = True
        self._out.clear()
        self.entry["link"].dropped()
        self._pending.clear()
        self.entry["world"].events["disconnects"] += 1
        self.entry["fw"].emit = lambda text: None  # nobody is listening any more

    def _check(self) -> None:
        if not self.is_open:
            raise PortNotOpenError()
        if self._dead:
            raise SerialException("device reports readiness to read but returned no data "
                                  "(device disconnected or multiple access on port?)")

    def _release(self) -> None:
        now = time.monotonic()
        due = [p for p in self._pending if p[0] <= now]
        self._pending = [p for p in self._pending if p[0] > now]
        for _, line in due:
            self._put(line)

    # --- pyserial API ---------------------------------------------------------------------------
    @property
    def in_waiting(self) -> int:
        self._check()
        self._release()
        return len(self._out)

    def read(self, size: int = 1) -> bytes:
        self._check()
        self._deaf = False
        deadline = time.monotonic() + (self._timeout if self._timeout is not None else 3600.0)
        while True:
            self._release()
            if not self._out and (self._timeout != 0 or time.monotonic() - self._queued_at > LATE_S):
                self.entry["fw"].flush()  # the host waits: the move queued last gets no successor in time
            self.entry["fw"].tick()
            if self._out or time.monotonic() >= deadline:
                break
            time.sleep(min(0.002, max(0.0, deadline - time.monotonic())))
        size = min(size, self.entry["link"].heard_by_now(len(self._out)))
        data = bytes(self._out[:size])
        del self._out[:size]
        self.entry["link"].read(len(data), self.entry["fw"].skew)
        return data

    def write(self, data: bytes) -> int:
        self._check()
        fw: Firmware = self.entry["fw"]
        clock: LinkClock = self.entry["link"]
        fw.arrival_s = clock.arrival(len(data))  # the firmware idles until then if it has nothing to do
        waiting = fw.pending[0] if fw.pending is not None else None
        fw.receive(bytes(data), self._before_line)
        if fw.pending is not None and fw.pending[0] != waiting:  # (not a retransmission of it)
            self._queued_at = time.monotonic()
        return len(data)

    def reset_input_buffer(self) -> None:
        self._check()
        self._out.clear()
        self.entry["link"].dropped()

    def reset_output_buffer(self) -> None:
        self._check()

    def flush(self) -> None:
        if self.is_open:
            self._check()

    def _update_dtr_state(self) -> None:
        pass

    def _update_rts_state(self) -> None:
        pass

    def _update_break_state(self) -> None:
        pass
