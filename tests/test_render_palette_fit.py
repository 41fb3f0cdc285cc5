import numpy as np

from brushbot.core.brush import Brush, Canvas
from brushbot.core.painting import Painting, PaletteColor
from brushbot.render.export import render_painting
from brushbot.render.palette_fit import refine_paints, stroke_area


def painting(paints):
    rng = np.random.default_rng(0)
    ctrl = rng.random((40, 1, 2)) * 0.8 + 0.1 + rng.normal(0, 0.1, (40, 3, 2)) * [[0], [1], [1]]
    p = Painting.from_arrays(Canvas(aspect=1.0), Brush(), np.clip(ctrl, 0, 1), np.zeros((40, 3)))
    index = np.arange(40) % 3  # paint 4 is never used
    return p.with_palette([PaletteColor(tuple(c)) for c in paints], index)


def test_refitted_paints_are_the_ones_that_painted_the_picture_and_unused_ones_go():
    true = [(0.8, 0.3, 0.2), (0.2, 0.6, 0.3), (0.1, 0.2, 0.7), (1.0, 1.0, 0.0)]
    target = render_painting(painting(true), 96).astype(np.float32) / 255
    off = [(0.6, 0.4, 0.3), (0.3, 0.5, 0.4), (0.2, 0.3, 0.5), (1.0, 1.0, 0.0)]
    before = painting(off)
    fitted = refine_paints(before, target)
    assert len(fitted.palette) == 3  # the unused paint is not a paint of the painting
    got = {tuple(np.round(p.rgb, 2)) for p in fitted.palette}
    assert all(any(np.allclose(g, t, atol=0.02) for g in got) for t in true[:3])
    err = [float(((render_painting(p, 96) / 255 - target) ** 2).mean()) for p in (before, fitted)]
    assert err[1] < 0.05 * err[0]
    area = np.bincount(before.color, weights=stroke_area(before))
    assert np.allclose(sorted(p.share for p in fitted.palette), sorted(area / area.sum()))
    assert np.array_equal(fitted.ctrl, before.ctrl)  # the strokes stay as planned


def test_reassigning_gives_visible_strokes_the_paint_of_the_photo_under_them():
    true = [(0.8, 0.3, 0.2), (0.2, 0.6, 0.3), (0.1, 0.2, 0.7)]
    good = painting(true + [(1.0, 1.0, 0.0)])
    target = render_painting(good, 256).astype(np.float32) / 255  # the map path (>= 256 px)
    scrambled = np.random.default_rng(1).integers(0, 3, len(good))  # strokes in random paints
    wrong = good.with_palette(good.palette, scrambled)
    fixed = refine_paints(wrong, target, reassign=True)
    mixes_only = refine_paints(wrong, target)
    err = [float(((render_painting(p, 256) / 255 - target) ** 2).mean()) for p in (wrong, mixes_only, fixed)]
    assert err[2] < 0.05 * err[0] and err[2] < 0.2 * err[1]


def test_on_large_paintings_each_paint_is_the_least_squares_fit_of_the_pixels_it_shows():
    """The map path's per-paint means are the dense least-squares solve of a one-hot visibility."""
    from brushbot.render.export import draw_ids
    from brushbot.render.palette_fit import _fit_from_map, _fit_from_visibility

    p = painting([(0.8, 0.3, 0.2), (0.2, 0.6, 0.3), (0.1, 0.2, 0.7), (1.0, 1.0, 0.0)])
    rng = np.random.default_rng(2)
    y = rng.random((256 * 256, 3))
    owner = draw_ids(p, 256).reshape(-1)
    old = np.array([c.rgb for c in p.palette])
    v = np.zeros((len(y), len(old)))
    v[np.flatnonzero(owner >= 0), p.color[owner[owner >= 0]]] = 1.0
    used = np.bincount(p.color, minlength=len(old)) > 0
    dense = _fit_from_visibility(v, y, old, p.canvas.background, used)
    assert np.allclose(_fit_from_map(p.color, owner, y, old), dense, atol=1e-8)
    assert not np.allclose(dense[:3], old[:3], atol=0.05)  # the fit moved the paints
