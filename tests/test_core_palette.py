import warnings
from pathlib import Path

import numpy as np
from skimage.color import deltaE_ciede2000, lab2rgb, rgb2lab

from brushbot.core.mixing import BASE_PAINTS, mix, mixing_hints
from brushbot.core.palette import kmeans, nearest, photo_paints, to_lab, to_rgb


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


def test_lab_conversions_match_scikit_image():
    rng = np.random.default_rng(3)
    g = np.linspace(0.0, 1.0, 33)
    rgb = np.r_[np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3), rng.random((20_000, 3))]
    lab = to_lab(rgb)
    assert lab.dtype == np.float64 and lab.shape == rgb.shape
    assert np.abs(lab - rgb2lab(rgb.reshape(-1, 1, 3)).reshape(-1, 3)).max() < 1e-9
    assert np.abs(to_rgb(lab) - rgb).max() < 1e-9
    wild = np.c_[rng.uniform(-10, 110, 20_000), rng.uniform(-150, 150, (20_000, 2))]  # mostly out of gamut
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # skimage warns of the negative Z it clips
        ref = np.clip(lab2rgb(wild.reshape(-1, 1, 3)).reshape(-1, 3), 0.0, 1.0)
    assert np.abs(to_rgb(wild) - ref).max() < 1e-9
    assert to_lab(rgb[7]).shape == (3,) and to_lab(np.zeros((0, 3))).shape == (0, 3)


def test_nearest_chooses_as_scikit_image_does_on_the_example_photo():
    import cv2

    bgr = cv2.imread(str(Path(__file__).parents[1] / "examples" / "astronaut.png"))
    photo = bgr[..., ::-1].astype(np.float32) / 255
    rng = np.random.default_rng(4)
    cols = rng.random((10_000, 3))
    for k in (5, 10, 16):
        pal = photo_paints(cv2.resize(photo, (128, 128), interpolation=cv2.INTER_AREA), k, seed=0)
        lab = rgb2lab(cols.reshape(-1, 1, 3))  # (N, 1, 3)
        pal_lab = rgb2lab(np.array([p.rgb for p in pal]).reshape(1, -1, 3))  # (1, K, 3)
        shape = (len(cols), len(pal), 3)
        ref = deltaE_ciede2000(np.broadcast_to(lab, shape), np.broadcast_to(pal_lab, shape)).argmin(1)
        assert np.array_equal(nearest(cols, pal), ref)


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
