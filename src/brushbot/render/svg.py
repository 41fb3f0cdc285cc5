"""SVG export in millimetres, in paint order: one layer per *run* of one paint.

Opaque paint makes the stacking order part of the picture (a late background stroke covers the
face), so strokes are never regrouped by colour: a new layer starts each time the paint or the
brush width changes. Each layer is an Inkscape layer and carries what vpype and plotter tools read
from a group — ``stroke`` (the paint), ``stroke-width`` (the brush), round caps — and each stroke
is its quadratic Bézier (``M p0 Q p1 p2``) with no attributes of its own. The paper is the
document's page colour (Inkscape's ``pagecolor``), not a shape: a plotter must not draw it.
"""

from __future__ import annotations

from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

import numpy as np

from brushbot.core.painting import Painting, rgb_to_hex


@dataclass(frozen=True)
class Run:
    """Consecutive strokes ``start .. stop - 1`` with one paint and one brush width."""

    start: int
    stop: int
    hex: str
    color: int  # palette index, -1 for a continuous-colour stroke
    width: float  # canvas units

    def label(self, number: int) -> str:
        """``"7 · paint 3 #a1b2c3 · strokes 201-245"``: the run's number comes first, as vpype takes
        a layer's id from the first digits of its label (runs of one paint stay apart)."""
        paint = f"paint {self.color + 1} {self.hex}" if self.color >= 0 else self.hex
        first, last = self.start + 1, self.stop
        strokes = f"stroke {first}" if first == last else f"strokes {first}-{last}"
        return f"{number} · {paint} · {strokes}"


def colour_runs(painting: Painting) -> list[Run]:
    """The painting cut into runs of one paint and width, in paint order."""
    runs: list[Run] = []
    widths = np.round(np.asarray(painting.widths), 9)
    for i in range(len(painting)):
        c = int(painting.color[i])
        hexcol = painting.palette[c].hex if c >= 0 else rgb_to_hex(painting.rgb[i])
        w = float(widths[i])
        last = runs[-1] if runs else None
        if last is not None and last.hex == hexcol and last.color == c and last.width == w:
            runs[-1] = Run(last.start, i + 1, hexcol, c, w)
        else:
            runs.append(Run(i, i + 1, hexcol, c, w))
    return runs


def to_svg(painting: Painting) -> str:
    mm = painting.canvas.width_mm
    w, h = mm, painting.canvas.height_mm
    paper = rgb_to_hex(painting.canvas.background)
    out = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        '<svg xmlns="http://www.w3.org/2000/svg" '
        'xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape" '
        'xmlns:sodipodi="http://sodipodi.sourceforge.net/DTD/sodipodi-0.dtd" '
        f'width="{w:.3f}mm" height="{h:.3f}mm" viewBox="0 0 {w:.3f} {h:.3f}">',
        f'  <sodipodi:namedview id="paper" pagecolor="{paper}" bordercolor="#666666" '
        'inkscape:pageopacity="1" inkscape:document-units="mm"/>',
    ]
    for n, run in enumerate(colour_runs(painting), start=1):
        out.append(f'  <g inkscape:groupmode="layer" id="layer{n}" inkscape:label={quoteattr(run.label(n))} '
                   f'fill="none" stroke="{run.hex}" stroke-width="{run.width * mm:.3f}" '
                   'stroke-linecap="round" stroke-linejoin="round">')
        for i in range(run.start, run.stop):
            p = painting.ctrl[i] * mm
            out.append(f'    <path id="s{int(painting.ids[i])}" d="M {p[0,0]:.3f} {p[0,1]:.3f} '
                       f'Q {p[1,0]:.3f} {p[1,1]:.3f} {p[2,0]:.3f} {p[2,1]:.3f}"/>')
        out.append("  </g>")
    out.append("</svg>")
    return "\n".join(out) + "\n"

