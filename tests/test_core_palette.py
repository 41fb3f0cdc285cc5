import numpy as np
from skimage.color import deltaE_ciede2000

from brushbot.core.mixing import BASE_PAINTS, mix, mixing_hints
from brushbot.core.palette import kmeans, nearest, photo_paints, to_lab


def two_tone(h=40, w=60):
    img = np.zeros((h, w, 3), np.float32)
    img[:, : w // 4] = (0.9, 0.1, 0.1)
    img[:, w // 4 :] = (0.1, 0.2, 0.8)
    return img


def test_photo_paints_finds_the_colours_and_their_shares():
    pal = photo_paints(two_tone(), k=2, seed=0)
    assert len(pal) == 2
    assert np.allclose(pal[0].rgb, (0.1, 0.2, 0.8), atol=0.02) and np.allclose(pal[1].rgb, (0.9, 0.1, 0.1), atol=0.02)
    assert pal[0].share > pal[1].share and abs(sum(p.share for p in pal) - 1) < 1e-9


def test_photo_paints_are_deterministic_given_the_seed_and_sample_big_photos():
    rng = np.random.default_rng(1)
    img = rng.random((300, 300, 3)).astype(np.float32)
    a = [p.hex for p in photo_paints(img, k=6, seed=4)]
    b = [p.hex for p in photo_paints(img, k=6, seed=4)]
    assert a == b and len(a) == 6


def test_nearest_matches_a_plain_loop_over_ciede2000():
    rng = np.random.default_rng(2)
    pal = photo_paints(rng.random((30, 30, 3)), k=5, seed=0)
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


def test_a_tube_is_its_own_recipe_and_mixing_is_subtractive_as_coloraide_mixes():
    from coloraide.everything import ColorAll

    names = list(BASE_PAINTS)
    hint = mixing_hints(np.array([BASE_PAINTS["ultramarine blue"]]))[0]
    assert hint.parts == (("ultramarine blue", 1),) and hint.delta_e < 1e-6
    base = np.array([BASE_PAINTS[n] for n in names])
    yellow, blue = names.index("cadmium yellow"), names.index("ultramarine blue")
    for p_yellow, p_blue in ((1, 1), (3, 1), (1, 4)):
        parts = np.zeros((1, len(names)))
        parts[0, yellow], parts[0, blue] = p_yellow, p_blue
        ours = mix(parts, base)[0]
        ref = ColorAll("srgb", list(base[yellow])).mix(ColorAll("srgb", list(base[blue])), p_blue / (p_yellow + p_blue),
                                                       method="spectral", space="srgb").convert("srgb")
        assert np.allclose(ours, ref.coords(), atol=1e-3)
    green = mix(np.eye(len(names))[[yellow]] + np.eye(len(names))[[blue]], base)[0]
    assert green[1] > green[0] and green[1] > green[2]  # blue + yellow make green, not grey
    light = mixing_hints(np.array([[0.85, 0.75, 0.65]]))[0]  # a light skin tone needs white
    assert "titanium white" in str(light) and light.delta_e < 5
