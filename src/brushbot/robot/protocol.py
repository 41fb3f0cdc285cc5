"""Host–firmware protocol (version :data:`PROTOCOL_VERSION`): ASCII lines, sequence numbers, one reply per command.

Host → arm:  ``<seq> <op> [args…]\\n``   (seq 1…65535, op one letter)
  ``V`` version · ``?`` status · ``M a0 … a5 speed`` synchronised move (degrees, 2 decimals;
  speed in °/s of the joint that moves most; optional ``prev``: the move it must follow; moves
  queue behind the running one) · ``H`` hold · ``R`` resume · ``W ms`` watchdog ·
  ``L d0 … d5`` brush-lift offsets applied by the watchdog.
Arm → host: ``ok <seq> [payload]`` or ``err <seq> <code> <text>`` once the command is done;
  a boot banner ``brushbot-braccio fw=<x.y.z> proto=<n>`` after every reset; ``# …`` notes.
A move whose sequence number equals the last completed one is acknowledged again without moving,
so retransmitting after a lost reply never paints twice. Full description: docs/ROBOT.md.
"""

from __future__ import annotations

from dataclasses import dataclass

#: 2: moves queue behind the running one (the ok still comes when a move is done).
PROTOCOL_VERSION = 2
#: Moves the firmware queues behind the running one (firmware/motion.h MOTION_QUEUE).
QUEUE = 4
BANNER_PREFIX = "brushbot-braccio"
MAX_LINE = 96
SEQ_MOD = 65536

#: Error codes shared with the firmware (firmware/protocol.h).
ERR_SYNTAX, ERR_UNKNOWN, ERR_RANGE, ERR_HELD, ERR_BUSY, ERR_TOOLONG, ERR_ORDER = 1, 2, 3, 4, 5, 6, 7
STATES = ("idle", "move", "hold")


def next_seq(seq: int) -> int:
    """Sequence numbers run 1…65535 and wrap, skipping 0 (which means "none yet")."""
    return seq % (SEQ_MOD - 1) + 1


def _deg(v: float) -> str:
    return f"{v:.2f}"


def encode_move(seq: int, angles: tuple[float, ...] | list[float], speed: float, prev: int = 0) -> bytes:
    """``prev``: the move this one must follow (sent ahead into the queue); the board refuses it
    (``err 7``) unless that was the last move it accepted, so a lost line never reorders moves."""
    if len(angles) != 6:
        raise ValueError("a move needs six joint angles")
    tail = f" {prev}" if prev else ""
    return (f"{seq} M " + " ".join(_deg(a) for a in angles) + f" {speed:.1f}{tail}\n").encode("ascii")


def encode(seq: int, op: str, *args: float | int) -> bytes:
    """Any command line; numbers are written the way the firmware parses them."""
    parts = [str(seq), op] + [_deg(a) if isinstance(a, float) else str(a) for a in args]
    return (" ".join(parts) + "\n").encode("ascii")


@dataclass(frozen=True)
class Reply:
    ok: bool
    seq: int
    code: int = 0
    text: str = ""
    fields: tuple[str, ...] = ()


@dataclass(frozen=True)
class Banner:
    firmware: str
    protocol: int


@dataclass(frozen=True)
class Status:
    state: str
    angles: tuple[float, ...]
    last: int  # sequence number of the last completed move (0: none since boot)


Message = Reply | Banner | None


def decode(raw: bytes) -> Message:
    """One received line → Reply, Banner, or None for notes, noise and garbage."""
    try:
        line = raw.decode("ascii").strip()
    except UnicodeDecodeError:
        return None
    if not line or line.startswith("#"):
        return None
    parts = line.split()
    if parts[0] == BANNER_PREFIX:
        kv = dict(p.split("=", 1) for p in parts[1:] if "=" in p)
        try:
            return Banner(kv.get("fw", "?"), int(kv.get("proto", "0")))
        except ValueError:
            return None
    try:
        if parts[0] == "ok" and len(parts) >= 2:
            return Reply(True, int(parts[1]), fields=tuple(parts[2:]))
        if parts[0] == "err" and len(parts) >= 3:
            return Reply(False, int(parts[1]), int(parts[2]), " ".join(parts[3:]))
    except ValueError:
        return None
    return None


def parse_status(reply: Reply) -> Status:
    """The payload of ``ok <seq> <state> a0 … a5 <last>``."""
    f = reply.fields
    if len(f) != 8 or f[0] not in STATES:
        raise ValueError(f"malformed status reply: {' '.join(f)!r}")
    return Status(f[0], tuple(float(x) for x in f[1:7]), int(f[7]))


def parse_version(reply: Reply) -> Banner:
    kv = dict(p.split("=", 1) for p in reply.fields if "=" in p)
    return Banner(kv.get("fw", "?"), int(kv.get("proto", "0")))
