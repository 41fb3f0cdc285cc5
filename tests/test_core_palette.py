import numpy as np
from skimage.color import deltaE_ciede2000

from brushbot.core.palette import extract_palette, kmeans, nearest, palette_for_strokes, to_lab


def two_tone(h=40, w=60):
    img = np.zeros((h, w, 3), np.float32)
    img[:, : w // 4] = (0.9, 0.1, 0.1)
    img[:, w // 4 :] = (0.1, 0.2, 0.8)
    return img


def test_palette_finds_the_colours_and_their_shares():
    pal = extract_palette(two_tone(), k=2, seed=0)
    assert len(pal) == 2
    assert abs(pal[0].share - 0.75) < 0.02 and abs(pal[1].share - 0.25) < 0.02
    assert np.allclose(pal[0].rgb, (0.1, 0.2, 0.8), atol=0.02)
    assert sum(p.share for p in pal) == 1.0 or abs(sum(p.share for p in pal) - 1) < 1e-9


def test_palette_is_deterministic_given_the_seed():
    rng = np.random.default_rng(1)
    img = rng.random((50, 50, 3)).astype(np.float32)
    a = [p.hex for p in extract_palette(img, k=6, seed=4)]
    b = [p.hex for p in extract_palette(img, k=6, seed=4)]
    assert a == b


def test_nearest_matches_a_plain_loop_over_ciede2000():
    rng = np.random.default_rng(2)
    pal = extract_palette(rng.random((30, 30, 3)), k=5, seed=0)
    cols = rng.random((40, 3))
    fast = nearest(cols, pal)
    pal_lab = [np.array(p.lab) for p in pal]
    slow = [int(np.argmin([deltaE_ciede2000(to_lab(c), pl) for pl in pal_lab])) for c in cols]
    assert list(fast) == slow


def test_weighted_kmeans_counts_heavy_points_more():
    pts = np.array([[0.0, 0.0], [10.0, 0.0]])
    centres, labels = kmeans(pts, 1, weight=np.array([3.0, 1.0]))
    assert abs(centres[0, 0] - 2.5) < 0.2  # the weighted mean, not the plain one (5)
    assert list(labels) == [0, 0]


def test_stroke_palette_shares_follow_painted_area():
    rgb = np.array([(0.9, 0.1, 0.1)] * 5 + [(0.1, 0.2, 0.8)] * 5)
    area = np.array([1.0] * 5 + [3.0] * 5)
    pal = palette_for_strokes(rgb, area, k=2, seed=0)
    assert np.allclose(pal[0].rgb, (0.1, 0.2, 0.8), atol=0.01)
    assert abs(pal[0].share - 0.75) < 1e-9 and abs(pal[1].share - 0.25) < 1e-9


def test_light_strokes_still_get_their_own_paint_when_there_is_room():
    rgb = np.array([(0.9, 0.1, 0.1), (0.1, 0.8, 0.2), (0.1, 0.2, 0.8)])
    pal = palette_for_strokes(rgb, np.array([1e-9, 5.0, 1e-9]), k=3, seed=0)
    assert len(pal) == 3 and pal[0].share > 0.999
    assert np.allclose(pal[0].rgb, (0.1, 0.8, 0.2), atol=0.01)
