import numpy as np
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from brushbot.core.brush import Brush, Canvas
from brushbot.core.painting import Painting
from brushbot.render.export import render_painting
from brushbot.render.fitted import composite_fitted
from brushbot.render.raster import blank, composite


def random_strokes(n, seed=0):
    rng = np.random.default_rng(seed)
    start = rng.random((n, 1, 2)) * 0.8 + 0.1
    return np.clip(start + (rng.random((n, 3, 2)) - 0.5) * 0.5, 0, 1)


def test_differentiable_and_export_rasters_agree_on_random_strokes():
    brush = Brush()
    ious = []
    for ctrl in random_strokes(40, seed=3):
        p = Painting.from_arrays(Canvas(), brush, ctrl[None], np.zeros((1, 3)))
        a = render_painting(p, 128)[..., 0] < 128
        t = torch.tensor(p.ctrl, dtype=torch.float32)[None]
        c = composite(blank(1, 128, 128), t, torch.zeros(1, 1, 3), brush)[0, 0].numpy() < 0.5
        ious.append((a & c).sum() / max(1, (a | c).sum()))
    assert np.mean(ious) >= 0.97
    assert np.min(ious) >= 0.9


def test_a_horizontal_stroke_covers_the_brush_width():
    brush = Brush()
    ctrl = torch.tensor([[[[0.3, 0.505], [0.5, 0.505], [0.7, 0.505]]]])  # centre on a pixel centre
    c = composite(blank(1, 100, 100), ctrl, torch.zeros(1, 1, 3), brush)[0, 0]
    column = (c[:, 50] < 0.5).sum().item()
    assert column == 5  # 5 % of 100 px
    assert c[50, 25] == 1.0 and c[50, 75] == 1.0  # caps stop at ±radius beyond the ends


def test_gradients_reach_control_points_and_colour():
    brush = Brush()
    ctrl = torch.tensor(random_strokes(4), dtype=torch.float32)[None].requires_grad_()
    rgb = torch.rand(1, 4, 3, requires_grad=True)
    target = torch.rand(1, 3, 64, 64)
    loss = ((composite(blank(1, 64, 64), ctrl, rgb, brush) - target) ** 2).mean()
    loss.backward()
    assert ctrl.grad.abs().sum() > 0 and rgb.grad.abs().sum() > 0


def test_later_strokes_cover_earlier_ones():
    brush = Brush()
    line = torch.tensor([[0.2, 0.5], [0.5, 0.5], [0.8, 0.5]])
    ctrl = torch.stack([line, line])[None]
    rgb = torch.tensor([[[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]])
    c = composite(blank(1, 64, 64), ctrl, rgb, brush)
    assert torch.allclose(c[0, :, 32, 32], torch.tensor([0.0, 0.0, 1.0]))


def test_fitted_colour_is_the_target_colour_under_the_stroke():
    brush = Brush()
    target = torch.zeros(1, 3, 64, 64)
    target[:, 1] = 0.6
    ctrl = torch.tensor([[[[0.3, 0.5], [0.5, 0.5], [0.7, 0.5]]]])
    canvas, rgb = composite_fitted(blank(1, 64, 64), ctrl, target, brush)
    assert torch.allclose(rgb[0, 0], torch.tensor([0.0, 0.6, 0.0]), atol=1e-4)
    assert torch.allclose(canvas[0, :, 32, 32], torch.tensor([0.0, 0.6, 0.0]), atol=1e-4)


def test_export_any_resolution_and_per_stroke_width():
    p = Painting.from_arrays(Canvas(aspect=0.5), Brush(), random_strokes(10), np.random.rand(10, 3))
    img = render_painting(p, 300)
    assert img.shape == (150, 300, 3) and img.dtype == np.uint8
    thin = Painting.from_arrays(Canvas(), Brush(), np.array([[[0.2, 0.50125], [0.5, 0.50125], [0.8, 0.50125]]]),
                                np.zeros((1, 3)), widths=np.array([0.0125]))
    col = (render_painting(thin, 400)[:, 200, 0] < 128).sum()
    assert col == 5


def test_direct_and_windowed_coverage_agree_with_their_gradients():
    from brushbot.render.raster import alpha_patches

    torch.manual_seed(0)
    ctrl = (torch.rand(6, 3, 2) * 70 + 20).requires_grad_()
    windowed, o1 = alpha_patches(ctrl, 3.2, 74, 128, 128, direct_below=0)
    direct, o2 = alpha_patches(ctrl, 3.2, 74, 128, 128, direct_below=10**12)
    assert torch.equal(o1, o2)
    assert torch.allclose(windowed, direct, atol=1e-6)
    g1, = torch.autograd.grad(windowed.pow(2).sum(), ctrl)
    g2, = torch.autograd.grad(direct.pow(2).sum(), ctrl)
    assert torch.allclose(g1, g2, atol=1e-4)


def test_fitted_compositing_in_place_matches_the_differentiable_path():
    """Without gradients strokes are painted in place through patch views; the result (order of
    overlapping strokes, colours, content weight, several paintings) must be the same."""
    torch.manual_seed(3)
    b, k = 3, 6
    ctrl = torch.rand(b, k, 3, 2) * 0.6 + 0.2  # crowded: the strokes overlap
    target, weight = torch.rand(b, 3, 48, 48), torch.rand(b, 1, 48, 48)
    start = torch.rand(b, 3, 48, 48)
    before = start.clone()
    with torch.no_grad():
        fast, rgb_fast = composite_fitted(start, ctrl, target, Brush(), weight=weight)
    slow, rgb_slow = composite_fitted(start, ctrl.clone().requires_grad_(True), target, Brush(), weight=weight)
    assert torch.allclose(fast, slow.detach(), atol=1e-6)
    assert torch.allclose(rgb_fast, rgb_slow.detach(), atol=1e-6)
    assert not torch.equal(fast, start)  # it painted something, and left its input alone
    assert torch.equal(start, before)


def test_strokes_that_share_no_pixel_are_painted_at_once_alike(monkeypatch):
    """A bundle whose strokes cover separate pixels is painted in one go; the result is the same
    as painting them one by one, and a bundle whose strokes do share pixels is not painted so."""
    import brushbot.render.fitted as fitted

    torch.manual_seed(4)
    apart = torch.stack([torch.tensor([[0.1 + 0.2 * i, 0.2], [0.12 + 0.2 * i, 0.4], [0.14 + 0.2 * i, 0.6]])
                         for i in range(4)])[None].expand(2, 4, 3, 2)
    crossing = torch.tensor([[[0.2, 0.5], [0.5, 0.5], [0.8, 0.5]], [[0.5, 0.2], [0.5, 0.5], [0.5, 0.8]]])[None]
    target, start = torch.rand(2, 3, 64, 64), torch.rand(2, 3, 64, 64)
    calls = []
    real = fitted._paint_apart
    monkeypatch.setattr(fitted, "_paint_apart", lambda *a: calls.append(real(*a)) or calls[-1])
    with torch.no_grad():
        at_once, _ = composite_fitted(start, apart, target, Brush())
        assert calls[-1] is not None  # painted at once
        one_by_one = fitted._paint_patches(start, *_patches(apart, target))
        assert torch.allclose(at_once, one_by_one, atol=1e-6)
        composite_fitted(start[:1], crossing, target[:1], Brush())
        assert calls[-1] is None  # they cross: painted in order


def _patches(ctrl: torch.Tensor, target: torch.Tensor):
    """What composite_fitted hands to the stroke-by-stroke painter: alpha, origins, colours."""
    from brushbot.render.fitted import best_colour
    from brushbot.render.raster import alpha_patches, patch_index, patch_size, to_pixels

    b, k = ctrl.shape[:2]
    w = target.shape[-1]
    alpha, origin = alpha_patches(to_pixels(ctrl.reshape(b * k, 3, 2), w), Brush().radius * w,
                                  patch_size(Brush(), w), w, w)
    ph, pw = alpha.shape[-2:]
    idx = patch_index(origin, ph, pw, w).view(b, 1, k * ph * pw).expand(b, 3, -1)
    goals = target.reshape(b, 3, w * w).gather(2, idx).view(b, 3, k, ph * pw)
    colours = best_colour(alpha.view(b, k, 1, ph * pw).transpose(1, 2), None, goals)
    return alpha.view(b * k, 1, ph, pw), origin, colours


def test_gradients_still_flow_after_painting_in_inference_mode():
    """Cached constant tensors first built under inference mode (painting) must not break
    autograd later in the same process (training, refinement)."""
    from brushbot.render.cache import cached_tensors

    @cached_tensors()
    def ramp(n: int) -> torch.Tensor:
        return torch.arange(float(n))

    with torch.inference_mode():
        ramp(7)
        composite(blank(1, 40, 40), torch.rand(1, 2, 3, 2), torch.rand(1, 2, 3), Brush())
    x = torch.ones(7, requires_grad=True)
    (ramp(7) * x).sum().backward()
    assert torch.equal(x.grad, torch.arange(7.0))
    ctrl = torch.rand(1, 2, 3, 2, requires_grad=True)
    composite(blank(1, 40, 40), ctrl, torch.rand(1, 2, 3), Brush()).sum().backward()
    assert ctrl.grad is not None and torch.isfinite(ctrl.grad).all()


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 8), st.booleans(), st.booleans())
def test_straight_strokes_are_painted_as_their_polylines(seed, k, crowded, weighted):
    """Straight strokes (the policy's, unless its head bends them) are painted as one segment
    each when nothing is differentiated: the canvases and colours of the 8-segment polyline
    painted stroke by stroke — overlapping or apart, at the border, dabs included."""
    from brushbot.render.straight import is_straight

    g = torch.Generator().manual_seed(seed)
    a = torch.rand(2, k, 2, generator=g) * (0.4 if crowded else 1.1) + (0.3 if crowded else -0.05)
    step = (torch.rand(2, k, 2, generator=g) - 0.5) * torch.rand(2, k, 1, generator=g) * 0.6
    a, b = a.clamp(0, 1), (a + step).clamp(0, 1)
    ctrl = torch.stack([a, (a + b) / 2, b], -2)
    assert is_straight(ctrl)
    target, start = torch.rand(2, 3, 48, 48, generator=g), torch.rand(2, 3, 48, 48, generator=g)
    weight = torch.rand(2, 1, 48, 48, generator=g) if weighted else None
    with torch.no_grad():
        fast, rgb_fast = composite_fitted(start, ctrl, target, Brush(), weight=weight)
    slow, rgb_slow = composite_fitted(start, ctrl.clone().requires_grad_(True), target, Brush(), weight=weight)
    assert torch.allclose(rgb_fast, rgb_slow.detach(), atol=1e-5)
    assert torch.allclose(fast, slow.detach(), atol=1e-5)


def test_straight_strokes_cover_their_exact_area_at_export_size():
    """Straight strokes are drawn as one rectangle and two round ends: the ink equals the capsule's
    area (2r·length + πr²), and a stroke bent by a hair (drawn sample by sample) inks alike."""
    from brushbot.render.export import draw_strokes

    rng = np.random.default_rng(0)
    for _ in range(20):
        a = rng.random(2) * 0.4 + 0.3
        theta, length = rng.random() * 6.28, rng.random() * 0.19 + 0.01
        b = a + length * np.array([np.cos(theta), np.sin(theta)])
        straight = np.stack([a, (a + b) / 2, b])[None]
        bent = straight.copy()
        bent[0, 1] += 1e-4 * np.array([-np.sin(theta), np.cos(theta)])
        inks = []
        for ctrl in (straight, bent):
            canvas = np.zeros((1024, 1024, 3), np.uint8)
            draw_strokes(canvas, ctrl, np.ones((1, 3)), 0.025, 1024)
            inks.append(canvas[..., 0].astype(float).sum() / 255 / 1024**2)
        exact = 2 * 0.025 * length + np.pi * 0.025**2
        assert abs(inks[0] / exact - 1) < 0.01
        assert abs(inks[0] / inks[1] - 1) < 0.005


def test_a_saved_painting_renders_as_the_painting_it_was_saved_from(tmp_path):
    """strokes.json keeps 0.1 µm: its straight strokes bend by that much, and must still be drawn
    as the straight strokes they were (the same pixels as painting.png, not sample by sample)."""
    from brushbot.core import strokes_file

    rng = np.random.default_rng(5)
    a = rng.random((300, 2)) * 0.8 + 0.1
    b = np.clip(a + (rng.random((300, 2)) - 0.5) * 0.4, 0, 1)
    ctrl = np.stack([a, (a + b) / 2, b], 1)
    p = Painting.from_arrays(Canvas(width_mm=200.0, aspect=1.0), Brush(), ctrl, rng.random((300, 3)))
    strokes_file.save(p, tmp_path / "s.json")
    again = strokes_file.load(tmp_path / "s.json")
    diff = np.abs(render_painting(p, 1024).astype(int) - render_painting(again, 1024).astype(int))
    assert (diff > 2).mean() < 1e-4
