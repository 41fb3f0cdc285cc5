import xml.etree.ElementTree as ET

import numpy as np
from PIL import Image

from brushbot.core.brush import Brush, Canvas
from brushbot.core.painting import Painting, PaletteColor
from brushbot.render.gif import frame_counts, write_gif
from brushbot.render.svg import to_svg

NS = {"svg": "http://www.w3.org/2000/svg", "ink": "http://www.inkscape.org/namespaces/inkscape"}


def painting():
    ctrl = np.array([[[0.1, 0.1], [0.2, 0.2], [0.3, 0.1]]] * 6) + np.arange(6)[:, None, None] * 0.1
    pal = [PaletteColor((1, 0, 0), 0.5), PaletteColor((0, 0, 1), 0.5)]
    p = Painting.from_arrays(Canvas(width_mm=200, aspect=1.5), Brush(), ctrl, np.zeros((6, 3)))
    return p.with_palette(pal, np.array([1, 1, 0, 1, 0, 0]))


def test_svg_has_mm_size_one_layer_per_colour_in_paint_order_and_the_beziers():
    root = ET.fromstring(to_svg(painting()))
    assert root.get("width") == "200.000mm" and root.get("height") == "300.000mm"
    assert root.get("viewBox") == "0 0 200.000 300.000"
    layers = root.findall("svg:g", NS)
    assert [g.get(f"{{{NS['ink']}}}groupmode") for g in layers] == ["layer", "layer"]
    assert [g.get("stroke") for g in layers] == ["#0000ff", "#ff0000"]  # first used first
    assert all(g.get("stroke-linecap") == "round" and g.get("stroke-width") == "10.000" for g in layers)
    paths = [p.get("d") for g in layers for p in g.findall("svg:path", NS)]
    assert len(paths) == 6 and all(" Q " in d for d in paths)
    assert paths[0].startswith("M 20.000 20.000 Q 40.000 40.000 60.000 20.000")


def test_gif_frames_cover_the_sequence_and_hold_the_last(tmp_path):
    assert frame_counts(0) == [0]
    counts = frame_counts(1000, 100)
    assert counts[0] == 0 and counts[-1] == 1000 and len(counts) == 101
    n = write_gif(painting(), tmp_path / "p.gif", width_px=64, frames=3)
    im = Image.open(tmp_path / "p.gif")
    assert im.n_frames == n == 4
    im.seek(n - 1)
    assert im.info["duration"] >= 1000
