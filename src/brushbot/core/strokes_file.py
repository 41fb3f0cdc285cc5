"""strokes.json: read, validate and write brushbot's versioned stroke-plan format."""

from __future__ import annotations

import functools
import json
import math
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from brushbot.core.atomic import write_text
from brushbot.core.brush import Brush, Canvas
from brushbot.core.errors import FormatError, InputError
from brushbot.core.painting import Painting, PaletteColor, hex_to_rgb, rgb_to_hex

FORMAT = "brushbot.strokes"
VERSION = 1
#: Allowance for rounding in files written by other tools (mm).
LENGTH_TOLERANCE_MM = 0.05


@functools.cache
def schema() -> dict[str, Any]:
    """The published JSON Schema (``brushbot/core/strokes.schema.json``)."""
    text = resources.files("brushbot.core").joinpath("strokes.schema.json").read_text("utf-8")
    return json.loads(text)


def to_dict(painting: Painting) -> dict[str, Any]:
    """The JSON document for a painting; geometry in millimetres."""
    mm = painting.canvas.width_mm
    strokes = []
    # the arrays converted once, not stroke by stroke (a 512-px paint writes over 3,000 strokes)
    points = np.round(painting.ctrl * mm, 4).tolist()
    own_width = (np.abs(painting.widths - painting.brush.width) > 1e-9).tolist()
    for i, (sid, pts, colour, width, own) in enumerate(zip(painting.ids.tolist(), points, painting.color.tolist(),
                                                              painting.widths.tolist(), own_width, strict=True)):
        item: dict[str, Any] = {"id": sid, "points": pts}
        if own:
            item["width_mm"] = round(width * mm, 4)
        if colour >= 0:
            item["color"] = colour
        else:
            item["hex"] = rgb_to_hex(painting.rgb[i])
        strokes.append(item)
    return {
        "format": FORMAT,
        "version": VERSION,
        "canvas": {
            **({"px": list(painting.meta["px"])} if painting.meta.get("px") else {}),
            "width_mm": mm,
            "height_mm": round(painting.canvas.height_mm, 4),
            "aspect": painting.canvas.aspect,
            "background": rgb_to_hex(painting.canvas.background),
        },
        "brush": {
            "width_mm": round(painting.brush.width * mm, 4),
            "max_length_mm": round(painting.brush.max_length * mm, 4),
            "opaque": True,
        },
        "palette": [
            {
                "hex": p.hex,
                **({"lab": [round(v, 3) for v in p.lab]} if p.lab is not None else {}),
                "share": round(p.share, 5),
            }
            for p in painting.palette
        ],
        "strokes": strokes,
        "meta": {k: v for k, v in painting.meta.items() if k != "px"},
    }


def dumps(painting: Painting) -> str:
    """The document, indented, with one stroke a line: readable, and written by json's C encoder
    (indented output is encoded in Python: 0.2 s for a 512-px paint's 3,000 strokes)."""
    doc = to_dict(painting)
    strokes = doc.pop("strokes")
    head = json.dumps(doc, indent=1)
    if not strokes:
        return head[:-2] + ',\n "strokes": []\n}\n'
    rows = ",\n  ".join(json.dumps(item, separators=(", ", ": ")) for item in strokes)
    return head[:-2] + ',\n "strokes": [\n  ' + rows + "\n ]\n}\n"


def save(painting: Painting, path: str | Path) -> None:
    """Write strokes.json atomically."""
    write_text(path, dumps(painting))


def _path_of(error: Any) -> str:
    """A ``jsonschema.ValidationError``'s place in the document."""
    return error.json_path


def validate(doc: Any) -> None:
    """Raise :class:`FormatError` naming the first problem and its JSON path."""
    if not isinstance(doc, dict):
        raise FormatError("strokes file: top level must be a JSON object")
    if doc.get("format") != FORMAT:
        raise FormatError(f"not a brushbot strokes file ($.format is {doc.get('format')!r}, expected {FORMAT!r})")
    version = doc.get("version")
    if version != VERSION:
        raise FormatError(
            f"strokes file version {version!r} is not supported (this brushbot reads version {VERSION}); "
            "upgrade brushbot or re-plan the painting"
        )
    import jsonschema  # only reading validates: writing a painting need not import it (0.1 s of start-up)

    validator = jsonschema.Draft202012Validator(schema())
    error = jsonschema.exceptions.best_match(validator.iter_errors(doc))
    if error is not None:
        raise FormatError(f"strokes file: {_path_of(error)}: {error.message}")
    n_pal = len(doc["palette"])
    ids = set()
    max_len = doc["brush"]["max_length_mm"] + LENGTH_TOLERANCE_MM
    for i, s in enumerate(doc["strokes"]):
        if s["id"] in ids:
            raise FormatError(f"strokes file: $.strokes[{i}].id: duplicate id {s['id']}")
        ids.add(s["id"])
        if "color" in s and s["color"] >= n_pal:
            raise FormatError(
                f"strokes file: $.strokes[{i}].color: index {s['color']} but the palette has {n_pal} colours"
            )
        if not all(math.isfinite(v) for p in s["points"] for v in p):
            raise FormatError(f"strokes file: $.strokes[{i}].points: not a finite number")
    if doc["strokes"]:
        from brushbot.core.geometry import arc_length

        pts = np.array([s["points"] for s in doc["strokes"]], dtype=np.float64)
        lengths = arc_length(pts)
        bad = np.nonzero(lengths > max_len)[0]
        if len(bad):
            i = int(bad[0])
            raise FormatError(
                f"strokes file: $.strokes[{i}].points: stroke is {lengths[i]:.1f} mm long, "
                f"over the brush limit of {doc['brush']['max_length_mm']} mm"
            )


def from_dict(doc: Any) -> Painting:
    validate(doc)
    c = doc["canvas"]
    mm = float(c["width_mm"])
    canvas = Canvas(
        width_mm=mm,
        aspect=float(c["height_mm"]) / mm,
        background=hex_to_rgb(c.get("background", "#ffffff")),
    )
    brush = Brush(width=doc["brush"]["width_mm"] / mm, max_length=doc["brush"]["max_length_mm"] / mm)
    palette = [
        PaletteColor(
            rgb=hex_to_rgb(p["hex"]),
            share=float(p.get("share", 0.0)),
            lab=tuple(p["lab"]) if "lab" in p else None,  # type: ignore[arg-type]
        )
        for p in doc["palette"]
    ]
    strokes = doc["strokes"]
    n = len(strokes)
    ctrl = np.array([s["points"] for s in strokes], dtype=np.float64).reshape(n, 3, 2) / mm
    color = np.array([s.get("color", -1) for s in strokes], dtype=np.int64)
    rgb = np.array(
        [palette[s["color"]].rgb if "color" in s else hex_to_rgb(s["hex"]) for s in strokes],
        dtype=np.float64,
    ).reshape(n, 3)
    widths = np.array([s.get("width_mm", doc["brush"]["width_mm"]) for s in strokes], dtype=np.float64) / mm
    meta = dict(doc.get("meta", {}))
    if "px" in c:
        meta["px"] = list(c["px"])
    return Painting(
        canvas=canvas, brush=brush, ctrl=ctrl, rgb=rgb, color=color,
        ids=np.array([s["id"] for s in strokes], dtype=np.int64), palette=palette, meta=meta,
        widths=widths,
    )


def loads(text: str) -> Painting:
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        where = f"line {exc.lineno} column {exc.colno}"
        raise FormatError(f"strokes file is not valid JSON: {exc.msg} at {where}") from None
    return from_dict(doc)


def load(path: str | Path) -> Painting:
    """Read and validate a strokes.json file."""
    p = Path(path)
    if not p.exists():
        raise InputError(f"no such file: {p}")
    if p.is_dir():
        raise InputError(f"{p} is a directory, expected a strokes.json file")
    try:
        text = p.read_text("utf-8")
    except UnicodeDecodeError:
        raise FormatError(f"{p}: not a text (UTF-8 JSON) file") from None
    except OSError as exc:
        raise InputError(f"cannot read {p}: {exc.strerror}") from None
    try:
        return loads(text)
    except FormatError as exc:
        raise FormatError(f"{p}: {exc}") from None
