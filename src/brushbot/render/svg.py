"""SVG export in millimetres: one Inkscape layer per colour in paint order (vpype reads them).

Each stroke is a quadratic Bézier path (``M p0 Q p1 p2``) with round caps and the brush width as
stroke width, so plotters and vpype see exactly the planned geometry.
"""

from __future__ import annotations

from xml.sax.saxutils import quoteattr

from brushbot.core.painting import Painting, rgb_to_hex


def _layers(painting: Painting) -> list[tuple[str, str, list[int]]]:
    """(label, hex, stroke indices) in order of each colour's first use."""
    keys: dict[str, tuple[str, list[int]]] = {}
    for i, s in enumerate(painting):
        if s.color >= 0:
            hexcol = painting.palette[s.color].hex
            key = f"{s.color + 1}"
        else:
            hexcol = rgb_to_hex(s.rgb)
            key = hexcol
        keys.setdefault(key, (hexcol, []))[1].append(i)
    return [(k, h, idx) for k, (h, idx) in keys.items()]


def to_svg(painting: Painting) -> str:
    mm = painting.canvas.width_mm
    w, h = mm, painting.canvas.height_mm
    bg = rgb_to_hex(painting.canvas.background)
    out = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<svg xmlns="http://www.w3.org/2000/svg" '
        f'xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape" '
        f'width="{w:.3f}mm" height="{h:.3f}mm" viewBox="0 0 {w:.3f} {h:.3f}">',
        f'  <rect x="0" y="0" width="{w:.3f}" height="{h:.3f}" fill="{bg}" inkscape:label="canvas"/>',
    ]
    for n, (key, hexcol, idx) in enumerate(_layers(painting), start=1):
        label = quoteattr(f"{n} {hexcol}" if not key.startswith("#") else hexcol)
        out.append(f'  <g inkscape:groupmode="layer" id="layer{n}" inkscape:label={label} '
                   f'fill="none" stroke="{hexcol}" stroke-linecap="round" stroke-linejoin="round" '
                   f'stroke-width="{painting.brush.width * mm:.3f}">')
        for i in idx:
            p = painting.ctrl[i] * mm
            extra = ""
            if abs(painting.widths[i] - painting.brush.width) > 1e-9:
                extra = f' stroke-width="{painting.widths[i] * mm:.3f}"'
            out.append(f'    <path id="s{int(painting.ids[i])}" d="M {p[0,0]:.3f} {p[0,1]:.3f} '
                       f'Q {p[1,0]:.3f} {p[1,1]:.3f} {p[2,0]:.3f} {p[2,1]:.3f}"{extra}/>')
        out.append("  </g>")
    out.append("</svg>")
    return "\n".join(out) + "\n"
