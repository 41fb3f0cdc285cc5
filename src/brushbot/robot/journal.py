"""The job journal: enough to resume a job exactly where the arm last confirmed a move.

Written atomically (temp file + rename) so a crash never leaves half a journal. It pins the
strokes file and the calibration by SHA-256: resuming against either changed would paint a
different picture on top of the half-finished one.

Between two saves (an fsync'd save costs ~8 ms, a move can take 20 ms) every move is also
appended to a progress log next to the journal: ``s <step> <seq>`` before a move is sent and
``a <step>`` once it is acknowledged. A plain ``write`` reaches the kernel at once, so a host
killed with ``kill -9`` loses nothing; loading replays the log over the saved journal.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from brushbot.core.atomic import write_text
from brushbot.robot.errors import JobError

FORMAT = "brushbot.robot-job"
VERSION = 1


def state_dir() -> Path:
    """``$BRUSHBOT_STATE_DIR``, else ``$XDG_STATE_HOME/brushbot``, else ``~/.local/state/brushbot``."""
    if os.environ.get("BRUSHBOT_STATE_DIR"):
        return Path(os.environ["BRUSHBOT_STATE_DIR"])
    base = os.environ.get("XDG_STATE_HOME") or str(Path.home() / ".local" / "state")
    return Path(base) / "brushbot"


def default_path() -> Path:
    return state_dir() / "robot-job.json"


def file_sha256(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@dataclass
class Journal:
    strokes_path: str
    strokes_sha256: str
    calibration_path: str | None
    calibration_sha256: str
    port: str
    options: dict[str, Any]
    total_steps: int
    done: int = 0  #: steps the arm acknowledged, in plan order
    state: str = "running"  #: running | paused | fault | done
    skipped: list[int] = field(default_factory=list)  #: stroke ids skipped at the pause menu
    paint: dict[str, Any] = field(default_factory=lambda: {"color": -1, "pot": -1, "used_mm": 0.0})
    faults: int = 0
    #: moves sent but not acknowledged at the last fault, in order: ``{"step", "seq"}`` each
    inflight: list[dict[str, int]] | None = None
    message: str = ""
    camera: str | None = None  #: photographs the sheet after each pass (robot run --camera)
    #: one entry per photographed pass: step, strokes, photo/canvas/difference files, mse (camera/)
    photos: list[dict[str, Any]] = field(default_factory=list)
    #: replanning from the photos: ``{"every": strokes, "target": photo path}`` (None: off)
    replan: dict[str, Any] | None = None
    #: one entry per replan: after how many strokes, strokes planned, the new strokes file
    replans: list[dict[str, Any]] = field(default_factory=list)
    #: the current plan continues an earlier one (``robot.plan.Start``; None: from a blank sheet)
    start: dict[str, Any] | None = None
    updated: float = 0.0
    path: str = ""

    def save(self) -> None:
        if self.path == os.devnull:  # a scratch journal (estimate, preview)
            return
        self.updated = time.time()
        doc = {"format": FORMAT, "version": VERSION, **{k: v for k, v in asdict(self).items() if k != "path"}}
        write_text(self.path, json.dumps(doc, indent=1) + "\n")
        with open(self.log_path, "wb"):  # the saved journal now holds everything logged
            pass

    @property
    def log_path(self) -> str:
        return self.path + ".log"

    def log_send(self, step: int, seq: int) -> None:
        """Move ``step`` is about to go out as ``seq`` (it may finish without us hearing back)."""
        self.inflight = [*(self.inflight or []), {"seq": seq, "step": step}]
        self._append(f"s {step} {seq}\n")

    def log_ack(self, step: int) -> None:
        """The arm confirmed move ``step`` (moves finish in the order sent)."""
        self.inflight = [e for e in self.inflight or [] if e["step"] > step] or None
        self._append(f"a {step}\n")

    def _append(self, line: str) -> None:
        if self.path == os.devnull:
            return
        fd = os.open(self.log_path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            os.write(fd, line.encode())
        finally:
            os.close(fd)

    def _replay(self) -> None:
        """Apply the progress logged after the last save (stale lines only ever lag behind)."""
        try:
            lines = Path(self.log_path).read_text("ascii").splitlines()
        except OSError:
            return
        for line in lines:
            parts = line.split()
            if len(parts) == 3 and parts[0] == "s" and int(parts[1]) >= self.done \
                    and all(e["step"] != int(parts[1]) for e in self.inflight or []):
                self.inflight = [*(self.inflight or []), {"seq": int(parts[2]), "step": int(parts[1])}]
            elif len(parts) == 2 and parts[0] == "a" and int(parts[1]) >= self.done:
                self.done = int(parts[1]) + 1
                self.inflight = [e for e in self.inflight or [] if e["step"] > self.done - 1] or None

    @classmethod
    def load(cls, path: str | Path | None = None) -> Journal:
        p = Path(path) if path is not None else default_path()
        if not p.exists():
            raise JobError(f"no saved robot job at {p}: start one with `brushbot robot run STROKES --port P`")
        try:
            doc = json.loads(p.read_text("utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise JobError(f"{p}: unreadable job journal ({exc})") from None
        if doc.get("format") != FORMAT or doc.get("version") != VERSION:
            raise JobError(f"{p}: not a brushbot robot job journal of version {VERSION}")
        doc = {k: v for k, v in doc.items() if k not in ("format", "version")}
        if isinstance(doc.get("inflight"), dict):  # written by a brushbot that sent one move at a time
            doc["inflight"] = [doc["inflight"]]
        try:
            j = cls(**doc, path=str(p))
            j._replay()
        except (TypeError, ValueError) as exc:
            raise JobError(f"{p}: malformed job journal ({exc})") from None
        return j

    def check_unchanged(self, strokes_sha: str, calibration_sha: str) -> None:
        """Refuse to resume over a changed plan or setup (say which one changed)."""
        if strokes_sha != self.strokes_sha256:
            raise JobError(f"{self.strokes_path} changed since the job started; refusing to resume "
                           "(start a new job with `brushbot robot run`)")
        if calibration_sha != self.calibration_sha256:
            raise JobError("the calibration changed since the job started; refusing to resume "
                           "(restore it, or start a new job with `brushbot robot run`)")
