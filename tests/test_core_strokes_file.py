import json

import numpy as np
import pytest

from brushbot.core import strokes_file
from brushbot.core.brush import Brush, Canvas
from brushbot.core.errors import FormatError, InputError
from brushbot.core.painting import Painting, PaletteColor


def make_painting(n=5, seed=0):
    rng = np.random.default_rng(seed)
    ctrl = rng.random((n, 3, 2)) * 0.3 + 0.2
    pal = [PaletteColor((1.0, 0.0, 0.0), 0.6, (53.2, 80.1, 67.2)), PaletteColor((0.0, 0.0, 1.0), 0.4)]
    p = Painting.from_arrays(Canvas(width_mm=200, aspect=1.25), Brush(), ctrl, rng.random((n, 3)),
                             meta={"planner": "search", "seed": 3, "px": [128, 160]})
    return p.with_palette(pal, np.arange(n) % 2)


def test_round_trip_keeps_geometry_palette_and_meta(tmp_path):
    p = make_painting()
    path = tmp_path / "strokes.json"
    strokes_file.save(p, path)
    q = strokes_file.load(path)
    np.testing.assert_allclose(q.ctrl, p.ctrl, atol=1e-5)
    assert list(q.color) == list(p.color)
    assert [c.hex for c in q.palette] == [c.hex for c in p.palette]
    assert q.canvas.height_mm == pytest.approx(250.0)
    assert q.meta["planner"] == "search" and q.meta["px"] == [128, 160]
    doc = json.loads(path.read_text())
    assert doc["format"] == "brushbot.strokes" and doc["version"] == 1
    assert doc["brush"]["width_mm"] == pytest.approx(10.0)


def test_per_stroke_widths_survive(tmp_path):
    p = make_painting()
    p.widths[2:] = 0.0125
    strokes_file.save(p, tmp_path / "s.json")
    q = strokes_file.load(tmp_path / "s.json")
    np.testing.assert_allclose(q.widths, p.widths, atol=1e-6)


def doc_of(p):
    return json.loads(strokes_file.dumps(p))


@pytest.mark.parametrize(
    "mutate, expected",
    [
        (lambda d: d.update(version=2), "version 2 is not supported"),
        (lambda d: d.update(format="other"), "not a brushbot strokes file"),
        (lambda d: d["strokes"][1].update(points=[[0, 0], [1, 1]]), "$.strokes[1].points"),
        (lambda d: d["strokes"][0].update(color=7), "$.strokes[0].color"),
        (lambda d: d["palette"][0].update(hex="red"), "$.palette[0].hex"),
        (lambda d: d["strokes"][2].update(id=d["strokes"][0]["id"]), "duplicate id"),
        (lambda d: d["canvas"].pop("width_mm"), "width_mm"),
        (lambda d: d["strokes"][3].update(points=[[0, 0], [150, 0], [200, 0]]), "over the brush limit"),
    ],
)
def test_invalid_documents_are_refused_with_the_json_path(mutate, expected):
    d = doc_of(make_painting())
    mutate(d)
    with pytest.raises(FormatError) as exc:
        strokes_file.from_dict(d)
    assert expected in str(exc.value)


def test_malformed_json_and_missing_files(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "brushbot.strokes", ')
    with pytest.raises(FormatError, match="not valid JSON"):
        strokes_file.load(bad)
    with pytest.raises(InputError, match="no such file"):
        strokes_file.load(tmp_path / "nope.json")
    with pytest.raises(InputError, match="directory"):
        strokes_file.load(tmp_path)


def test_schema_is_published_and_accepts_what_we_write():
    import jsonschema

    jsonschema.validate(doc_of(make_painting()), strokes_file.schema())
