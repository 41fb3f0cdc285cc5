"""Brush passes coarse to fine: the widest brush over the whole canvas, finer ones in windows
placed where the focus-weighted error is largest."""

from __future__ import annotations

import numpy as np
import pytest

from brushbot.planners.passes import BrushPass, WindowSettings, place_windows, plan_passes, window_side
from brushbot.planners.registry import make_planner


def test_a_window_goes_where_the_score_is_largest_and_the_next_one_elsewhere():
    score = np.zeros((40, 60))
    score[5:15, 40:50] = 1.0
    score[25:35, 5:15] = 0.8
    (y0, x0), (y1, x1) = place_windows(score, 10, 2, 1)
    assert (y0, x0) == (5, 40)
    assert (y1, x1) == (25, 5)  # the first window's pixels count no more


def test_windows_stay_inside_the_map_even_on_a_coarse_grid():
    score = np.random.default_rng(0).random((30, 50))
    for y, x in place_windows(score, 12, 5, 7):
        assert 0 <= y <= 30 - 12 and 0 <= x <= 50 - 12


def test_a_brush_is_the_planners_brush_in_its_window():
    assert window_side(0.025, 1.0) == pytest.approx(0.5)
    assert window_side(0.0125, 1.0) == pytest.approx(0.25)
    assert window_side(0.05, 1.0) == 1.0 and window_side(0.1, 0.6) == 0.6  # never past the canvas


def _photo() -> tuple[np.ndarray, np.ndarray]:
    """Detail everywhere; the focus lights only the left third."""
    rng = np.random.default_rng(3)
    img = np.kron(rng.random((12, 18, 3)), np.ones((8, 8, 1))).astype(np.float32)  # 96 x 144, landscape
    focus = np.full(img.shape[:2], 0.25, np.float32)
    focus[:, :48] = 5.0
    return img, focus


def test_passes_paint_coarse_to_fine_and_the_fine_strokes_where_the_focus_is():
    img, focus = _photo()
    passes = [BrushPass(0.0125, 40), BrushPass(0.05, 30), BrushPass(0.025, 40)]  # any order given
    strokes, windows = plan_passes(make_planner("greedy", reward="l2"), img, passes, focus=focus,
                                   settings=WindowSettings(per_window=20, batch=2))
    assert len(strokes.ctrl) == 110 and strokes.whole == 30
    widths = strokes.widths
    assert list(dict.fromkeys(widths.round(6))) == [0.05, 0.025, 0.0125]  # widest first, one run each
    assert np.all(np.diff(widths) <= 0)
    fine = strokes.ctrl[30:]
    assert np.mean(fine[:, :, 0].mean(1) < 1 / 3 + 0.1) > 0.8  # where the focus is
    # each window's strokes are painted together, region by region
    assert [w.first for w in windows] == sorted(w.first for w in windows)
    assert sum(w.count for w in windows) == 80
    for w in windows:
        mid = strokes.ctrl[w.first:w.first + w.count].mean(1)
        assert np.all(mid[:, 0] >= w.tile.x - 1e-9) and np.all(mid[:, 0] <= w.tile.x + w.tile.side + 1e-9)


def test_the_finer_passes_lower_the_error_the_whole_pass_leaves():
    from brushbot.render.export import draw_strokes

    img, focus = _photo()
    planner = make_planner("greedy", reward="l2")
    whole, _ = plan_passes(planner, img, [BrushPass(0.05, 60)], focus=np.ones_like(focus))
    both, _ = plan_passes(planner, img, [BrushPass(0.05, 60), BrushPass(0.0125, 60)], focus=np.ones_like(focus))

    def err(s) -> float:  # noqa: ANN001
        c = np.full((96, 144, 3), 255, np.uint8)
        draw_strokes(c, s.ctrl, s.rgb, s.widths / 2, 144)
        return float(np.mean((c / 255.0 - img) ** 2))

    assert err(both) < 0.9 * err(whole)
