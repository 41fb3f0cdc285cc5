import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from brushbot.core.brush import Brush, Canvas
from brushbot.core.painting import Painting, PaletteColor
from brushbot.core.palette import nearest, photo_paints
from brushbot.render.export import render_painting
from brushbot.render.gif import frame_counts, write_gif
from brushbot.render.svg import colour_runs, to_svg

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
NS = {"svg": "http://www.w3.org/2000/svg", "ink": "http://www.inkscape.org/namespaces/inkscape",
      "sodipodi": "http://sodipodi.sourceforge.net/DTD/sodipodi-0.dtd"}


def painting():
    ctrl = np.array([[[0.1, 0.1], [0.2, 0.2], [0.3, 0.1]]] * 6) + np.arange(6)[:, None, None] * 0.1
    pal = [PaletteColor((1, 0, 0), 0.5), PaletteColor((0, 0, 1), 0.5)]
    p = Painting.from_arrays(Canvas(width_mm=200, aspect=1.5), Brush(), ctrl, np.zeros((6, 3)))
    return p.with_palette(pal, np.array([1, 1, 0, 1, 0, 0]))


def test_svg_has_mm_size_one_layer_per_run_of_one_paint_in_paint_order_and_the_beziers():
    root = ET.fromstring(to_svg(painting()))
    assert root.get("width") == "200.000mm" and root.get("height") == "300.000mm"
    assert root.get("viewBox") == "0 0 200.000 300.000"
    layers = root.findall("svg:g", NS)
    assert [g.get(f"{{{NS['ink']}}}groupmode") for g in layers] == ["layer"] * 4
    # colours 1 1 0 1 0 0: a new layer each time the paint changes, never regrouped
    assert [g.get("stroke") for g in layers] == ["#0000ff", "#ff0000", "#0000ff", "#ff0000"]
    assert [len(g.findall("svg:path", NS)) for g in layers] == [2, 1, 1, 2]
    labels = [g.get(f"{{{NS['ink']}}}label") for g in layers]
    assert labels[0] == "1 · paint 2 #0000ff · strokes 1-2" and labels[1] == "2 · paint 1 #ff0000 · stroke 3"
    assert all(g.get("stroke-linecap") == "round" and g.get("stroke-width") == "10.000" for g in layers)
    paths = [p for g in layers for p in g.findall("svg:path", NS)]
    assert all(set(p.attrib) == {"id", "d"} for p in paths)  # nothing per stroke overrides the layer
    assert len(paths) == 6 and all(" Q " in p.get("d") for p in paths)
    assert paths[0].get("d").startswith("M 20.000 20.000 Q 40.000 40.000 60.000 20.000")
    # the paper is the page colour, not a shape a plotter would draw
    assert root.find("svg:rect", NS) is None
    assert root.find("sodipodi:namedview", NS).get("pagecolor") == "#ffffff"


def test_a_change_of_brush_width_starts_a_new_layer_with_its_own_width():
    p = painting()
    p = Painting(p.canvas, p.brush, p.ctrl, p.rgb, np.zeros(6, np.int64), p.ids, p.palette, {},
                 np.array([0.05, 0.05, 0.05, 0.02, 0.02, 0.05]))
    runs = colour_runs(p)
    assert [(r.start, r.stop) for r in runs] == [(0, 3), (3, 5), (5, 6)]
    layers = ET.fromstring(to_svg(p)).findall("svg:g", NS)
    assert [g.get("stroke-width") for g in layers] == ["10.000", "4.000", "10.000"]


def busy_painting(n: int = 600, seed: int = 0) -> Painting:
    """Overlapping strokes, a whole pass then finer tile strokes, each in the photo's colour under
    its middle snapped to 8 paints (neighbours alike, as in a plan)."""
    rng = np.random.default_rng(seed)
    aspect = 1.25
    start = rng.random((n, 1, 2)) * [0.9, aspect - 0.1] + 0.05
    ctrl = np.clip(start + rng.normal(0, 0.08, (n, 3, 2)) * [[0], [1], [1]], 0, [1, aspect])
    photo = np.asarray(Image.open(EXAMPLES / "astronaut.png").convert("RGB"), dtype=np.float64) / 255
    h, w = photo.shape[:2]
    mid = ctrl[:, 1] / [1, aspect]
    rgb = photo[(mid[:, 1] * (h - 1)).astype(int), (mid[:, 0] * (w - 1)).astype(int)]
    widths = np.where(np.arange(n) < n // 3, 0.05, 0.0125)
    p = Painting.from_arrays(Canvas(width_mm=200, aspect=aspect), Brush(), ctrl, rgb, widths=widths)
    pal = photo_paints(rgb[None], 8)
    return p.with_palette(pal, nearest(rgb, pal))


@pytest.mark.skipif(shutil.which("rsvg-convert") is None, reason="rsvg-convert (librsvg2-bin) not installed")
def test_the_svg_rendered_by_librsvg_looks_like_the_painting(tmp_path):
    p = busy_painting()
    (tmp_path / "p.svg").write_text(to_svg(p))
    subprocess.run(["rsvg-convert", "-w", "1024", "-b", "#ffffff", str(tmp_path / "p.svg"), "-o",
                    str(tmp_path / "r.png")], check=True)
    got = np.asarray(Image.open(tmp_path / "r.png").convert("RGB"), dtype=np.float64) / 255
    want = render_painting(p, 1024).astype(np.float64) / 255
    assert got.shape == want.shape
    assert (np.abs(got - want).max(-1) <= 0.1).mean() >= 0.99
    assert ((got - want) ** 2).mean() <= 0.001


def test_vpype_reads_one_layer_per_run_with_its_strokes_paint_and_width(tmp_path):
    vpype = pytest.importorskip("vpype")
    p = busy_painting(200)
    (tmp_path / "p.svg").write_text(to_svg(p))
    doc = vpype.read_multilayer_svg(str(tmp_path / "p.svg"), quantization=0.5)
    runs = colour_runs(p)
    assert sorted(doc.layers) == list(range(1, len(runs) + 1))
    px_per_mm = 96 / 25.4
    for n, run in enumerate(runs, start=1):
        layer = doc.layers[n]
        assert len(layer) == run.stop - run.start  # one path per stroke, nothing stray
        assert layer.property("vp_color").as_hex()[:7] == run.hex
        assert layer.property("vp_pen_width") == pytest.approx(run.width * 200 * px_per_mm, rel=1e-3)


def test_gif_frames_cover_the_sequence_and_hold_the_last(tmp_path):
    assert frame_counts(0) == [0]
    counts = frame_counts(300, 100)  # short plans: even spacing
    assert counts[0] == 0 and counts[-1] == 300 and len(counts) == 101
    n = write_gif(painting(), tmp_path / "p.gif", width_px=64, frames=3)
    im = Image.open(tmp_path / "p.gif")
    assert im.n_frames == n == 4
    im.seek(n - 1)
    assert im.info["duration"] >= 1000


def test_the_first_strokes_get_about_half_the_frames():
    counts = frame_counts(3325, 100)  # a default tiled plan: 200 whole + 25 x 125
    assert counts[0] == 0 and counts[-1] == 3325 and len(counts) == 101
    early = sum(1 for c in counts[1:] if c <= 200)
    assert 45 <= early <= 55


def test_gif_paper_is_the_paper_colour_not_a_tint(tmp_path):
    p = busy_painting(300)
    write_gif(p, tmp_path / "p.gif", width_px=96, frames=10)
    im = Image.open(tmp_path / "p.gif")
    first = np.asarray(im.convert("RGB"))
    assert (first == 255).all()  # frame 0: bare white paper
    im.seek(im.n_frames - 1)
    last = np.asarray(im.convert("RGB")).astype(int)
    want = render_painting(p, 96).astype(int)
    assert np.abs(last - want).mean() < 3
