"""The photo's walk through `brushbot paint`: which files a reader follows the photo through.

Runs ``brushbot paint examples/astronaut.png`` (small: 128 px, 20 + 4 x 5 strokes) under
:func:`sys.setprofile` and keeps the calls that *carry the photo*:

- a call is one of a Python function defined under ``src/brushbot``, in the main thread (work
  handed to another thread, such as the palette chosen while the mask is computed, is not
  followed), other than a dunder method (``len(painting)`` is not a step of the walk);
- it carries the photo when one of its arguments is the photo or was made from it: the command's
  PHOTO argument, or a value a photo-carrying call returned (by identity; also one level inside
  an argument: an element of a tuple, list or dict, or an attribute of an object); what a
  photo-carrying call returns carries the photo in turn (with its elements and attributes);
- a reader follows it ``--depth`` files deep (default 2): the command's file is depth 0, a call
  into another file than its caller's one deeper, a call within the caller's file as deep.

Consecutive photo-carrying calls in the same file are one *stay*; a *return* is a stay in a file
the walk had already left. The tool prints the stays in order (file, then the functions called
there), their count, the files and the returns.

    PYTHONPATH=src python tools/photo_walk.py [--depth N] [extra paint options ...]
"""

from __future__ import annotations

import sys
import tempfile
import threading
from pathlib import Path
from types import FrameType
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = str(ROOT / "src" / "brushbot")
PLAIN = (type(None), bool, int, float, complex, str, bytes)


class Walk:
    """The photo-carrying calls, in call order, and the values that carry the photo."""

    def __init__(self, photo: str) -> None:
        self.photo = photo
        self.carriers: dict[int, Any] = {}  # id → value (kept alive so an id is not reused)
        self.calls: list[tuple[str, str, int]] = []  # (file under src/brushbot, function, depth)
        self.walking: list[tuple[int, str, int]] = []  # (frame, file, depth) of the calls under way
        self.main = threading.main_thread()

    def _mark(self, value: Any) -> None:
        for v in (value, *_inside(value)):
            if not isinstance(v, PLAIN) or v is value and isinstance(v, str) and v == self.photo:
                self.carriers[id(v)] = v

    def _carries(self, value: Any) -> bool:
        return any(id(v) in self.carriers for v in (value, *_inside(value)))

    def profile(self, frame: FrameType, event: str, arg: Any) -> None:
        if threading.current_thread() is not self.main or event not in ("call", "return"):
            return
        path = frame.f_code.co_filename
        if not path.startswith(PACKAGE):
            return
        if event == "call":
            code = frame.f_code
            names = code.co_varnames[:code.co_argcount + code.co_kwonlyargcount
                                     + bool(code.co_flags & 4) + bool(code.co_flags & 8)]
            args = [frame.f_locals[n] for n in names if n in frame.f_locals]
            if code.co_name == "paint" and path.endswith("paint_cmd.py"):
                for a in args:
                    if str(a) == self.photo:
                        self._mark(a)
            if any(self._carries(a) for a in args):
                file = str(Path(path).relative_to(PACKAGE))
                depth = 0 if not self.walking else self.walking[-1][2] + (file != self.walking[-1][1])
                self.calls.append((file, code.co_qualname, depth))
                self.walking.append((id(frame), file, depth))
        elif self.walking and self.walking[-1][0] == id(frame):
            self.walking.pop()
            self._mark(arg)


def _inside(value: Any) -> list[Any]:
    """One level inside a value: its elements or attributes."""
    if isinstance(value, (tuple, list)):
        return list(value)
    if isinstance(value, dict):
        return list(value.values())
    attrs = getattr(value, "__dict__", None)
    if isinstance(attrs, dict):
        return list(attrs.values())
    return [getattr(value, s) for s in getattr(type(value), "__slots__", ()) if hasattr(value, s)]


def stays(calls: list[tuple[str, str, int]], depth: int) -> list[tuple[str, list[str]]]:
    """Consecutive calls in one file down to ``depth``, as (file, functions in the order first
    called)."""
    out: list[tuple[str, list[str]]] = []
    for file, fn, d in calls:
        if d > depth or fn.split(".")[-1].startswith("__"):
            continue
        if out and out[-1][0] == file:
            if fn not in out[-1][1]:
                out[-1][1].append(fn)
        else:
            out.append((file, [fn]))
    return out


def main(argv: list[str]) -> int:
    depth = 2
    if argv[:1] == ["--depth"]:
        depth, argv = int(argv[1]), argv[2:]
    sys.path.insert(0, str(ROOT / "src"))
    from brushbot.cli.app import get_app

    photo = str(ROOT / "examples" / "astronaut.png")
    with tempfile.TemporaryDirectory() as tmp:
        args = ["paint", photo, "-o", str(Path(tmp) / "out"), "--size", "128", "-n", "20", "--tiles", "2",
                "--tile-strokes", "5", "--quiet", *argv]
        walk = Walk(photo)
        sys.setprofile(walk.profile)
        try:
            get_app("paint")(args, standalone_mode=False)
        finally:
            sys.setprofile(None)
    seen: set[str] = set()
    returns = []
    walked = stays(walk.calls, depth)
    for i, (file, fns) in enumerate(walked, 1):
        back = file in seen
        returns += [file] if back else []
        seen.add(file)
        print(f"{i:3d} {'↩ ' if back else '  '}{file}: {', '.join(fns)}")
    print(f"depth {depth}: {len(walked)} stays in {len(seen)} files, {len(returns)} returns to a file already left")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
