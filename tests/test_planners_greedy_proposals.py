"""The gain map and its proposals (planners/greedy/proposals/), and the refined placement over them."""

import math

import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from brushbot.agent.actor import Actor
from brushbot.core.brush import Brush
from brushbot.planners.actions import chord_on_paper, decode
from brushbot.planners.cells import cell_centres
from brushbot.planners.greedy.proposals.bins import ANGLES, BINS, LENGTHS, bin_turn_length, nearest_proposals
from brushbot.planners.greedy.proposals.gain_map import GainMap
from brushbot.planners.greedy.proposals.selection import select_proposals
from brushbot.planners.scoring import stroke_gains
from brushbot.render.raster import blank


def proposal_actions(cells: torch.Tensor, bins: torch.Tensor, grid: int, max_length: float) -> torch.Tensor:
    """The 6-number actions of proposals: straight strokes centred on their cells (the part on the paper)."""
    centre = cell_centres(grid, "cpu")[cells]
    turn, length = bin_turn_length(bins)
    theta = turn * (2 * torch.pi)
    start, chord = chord_on_paper(centre, torch.cat([theta.cos(), theta.sin()], -1), length * (max_length / 2))
    flat = torch.full_like(turn, 0.5)
    return torch.cat([start, turn, chord / max_length, flat, flat], -1)


def gain_targets(cells, bins, canvas, target, weight, loss, brush, grid):
    """Exact gain, in map units (loss decrease per pixel and channel × 1000), of proposals painted alone."""
    ctrl = decode(proposal_actions(cells, bins, grid, brush.max_length), brush)
    gain, _ = stroke_gains(ctrl, canvas, target, weight, loss, brush)
    return gain * (1000.0 / (3 * canvas.shape[-1] * canvas.shape[-2]))


def test_bins_cover_half_a_turn_and_every_length():
    turn, length = bin_turn_length(torch.arange(BINS))
    assert sorted(set(turn.flatten().tolist())) == [a / (2 * ANGLES) for a in range(ANGLES)]
    assert torch.allclose(length.flatten().unique(), torch.tensor(sorted(LENGTHS)))


def test_proposals_are_straight_strokes_centred_on_their_cells():
    brush = Brush()
    cells = torch.tensor([[8 * 16 + 8, 7 * 16 + 9, 8 * 16 + 6]])
    bins = torch.tensor([[0, 5, 13]])
    ctrl = decode(proposal_actions(cells, bins, 16, brush.max_length), brush)
    centre = (torch.stack([cells % 16, cells // 16], -1).float() + 0.5) / 16
    assert torch.allclose((ctrl[..., 0, :] + ctrl[..., 2, :]) / 2, centre, atol=1e-5)
    assert torch.allclose(ctrl[..., 1, :], centre, atol=1e-5)  # no bend
    _, length = bin_turn_length(bins)
    chord = (ctrl[..., 2, :] - ctrl[..., 0, :]).norm(dim=-1)
    assert torch.allclose(chord, length[..., 0] * brush.max_length, atol=1e-5)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 40))
def test_closed_form_gain_is_the_weighted_gain_of_the_mean_colour(seed, n):
    """Line means of the closed-form features give exactly mean(w·e²) − mean(w·(y − c)²) over the
    same pixels, with c their mean target colour."""
    from brushbot.planners.greedy.proposals.closed_form import closed_form_features, closed_form_gain

    g = torch.Generator().manual_seed(seed)
    obs = torch.rand(1, 10, 1, n, generator=g, dtype=torch.float64)
    feats = closed_form_features(obs)[0, :, 0]  # (9, n)
    got = closed_form_gain(feats.mean(-1))
    canvas, y, w = obs[0, 0:3, 0], obs[0, 3:6, 0], obs[0, 9, 0]
    c = y.mean(-1, keepdim=True)
    want = (w * (canvas - y).pow(2).sum(0)).mean() - (w * (y - c).pow(2).sum(0)).mean()
    assert torch.allclose(got, want, atol=1e-9)


def test_an_untrained_map_already_ranks_proposals_like_the_exact_gains():
    """The closed-form prior alone: on a blank canvas its ratings follow the exact gains, and the
    proposal it rates best is nearly the best one."""
    from brushbot.agent.observation import EnvSpec, observe

    torch.manual_seed(0)
    yy, xx = torch.meshgrid(torch.linspace(0, 1, 64), torch.linspace(0, 1, 64), indexing="ij")
    inside = ((xx - 0.45) / 0.25) ** 2 + ((yy - 0.5) / 0.35) ** 2 < 1
    y = torch.where(inside, torch.tensor([0.8, 0.5, 0.4]).view(3, 1, 1), torch.tensor([0.1, 0.2, 0.3]).view(3, 1, 1))
    y = y[None]
    canvas = blank(1, 64, 64)
    obs = observe(canvas, y, torch.zeros(1), EnvSpec())
    with torch.no_grad():
        gain_map = GainMap(16, 0.5)
        pred = gain_map.rate(gain_map.pixel_features(obs)).permute(0, 2, 3, 1).reshape(1, -1)
    cells = torch.arange(256).repeat_interleave(BINS)[None]
    bins = torch.arange(BINS).repeat(256)[None]
    exact = gain_targets(cells, bins, canvas, y, None, "l2", Brush(), 16)
    corr = torch.corrcoef(torch.stack([pred[0], exact[0]]))[0, 1]
    assert corr > 0.9
    assert exact[0, pred[0].argmax()] > 0.8 * exact[0].max()


# --- the local rounds (the refined placement) ------------------------------------------------


def _bar_target(centre=(0.50, 0.55), turn=0.09, length=0.4, width=0.07):
    """A dark straight bar on white, placed off the proposal grid and between its directions."""
    yy, xx = torch.meshgrid(*(2 * [(torch.arange(64) + 0.5) / 64]), indexing="ij")
    th = turn * 2 * math.pi
    u = (xx - centre[0]) * math.cos(th) + (yy - centre[1]) * math.sin(th)
    v = -(xx - centre[0]) * math.sin(th) + (yy - centre[1]) * math.cos(th)
    bar = (u.abs() < length / 2) & (v.abs() < width / 2)
    return torch.where(bar, 0.1, 1.0).expand(1, 3, 64, 64).clone()


def test_the_local_round_moves_a_pick_onto_the_stroke_the_target_has():
    from brushbot.agent.observation import EnvSpec, observe

    y = _bar_target()
    obs = observe(blank(1, 64, 64), y, torch.zeros(1), EnvSpec())
    fine = GainMap(16, 0.5)
    with torch.no_grad():
        phi = fine.pixel_features(obs)
        cells, bins = select_proposals(fine.rate(phi), 1)
        mid, turn, length, chosen = fine.refine(phi, cells, bins)
    assert chosen is None  # no painting to score on
    coarse_mid = ((torch.stack([cells % 16, cells // 16], -1).float() + 0.5) / 16)[0, 0]
    coarse_turn, _ = bin_turn_length(bins)
    bar = torch.tensor([0.50, 0.55])

    def off(t):  # direction error of a straight stroke (half a turn is the same stroke)
        return abs((float(t) - 0.09 + 0.25) % 0.5 - 0.25)

    assert (mid[0, 0] - bar).norm() < (coarse_mid - bar).norm()
    assert off(turn) < off(coarse_turn)
    assert abs(float(length) * 0.5 - 0.4) <= 0.08  # the local lengths are 0.075 apart here


def test_a_refined_policy_file_keeps_its_mode_and_actions(tmp_path):
    from brushbot.agent.observation import EnvSpec
    from brushbot.agent.policy_file import load_policy, save_policy

    torch.manual_seed(0)
    spec = EnvSpec(use_mask=True)
    actor = Actor(5, 8, 64, spec.actor_channels, placement="refined").eval()
    torch.nn.init.normal_(actor.head[2].weight, std=0.1)  # a head that acts
    save_policy(tmp_path / "r.pt", actor, spec, 8, "cm-l1")
    loaded = load_policy(tmp_path / "r.pt").actor
    assert loaded.placement.name == "refined"
    obs = torch.rand(2, spec.actor_channels, 64, 64)
    with torch.no_grad():
        assert torch.allclose(loaded(obs), actor(obs), atol=1e-6)


def test_the_fine_blur_is_a_box_average_over_the_pixels_in_the_picture():
    """The fine map blurs by two matrix products; that is a 3 × 3 box mean with the padding not
    counted (what pooling computes, 4–6 × slower)."""
    import torch.nn.functional as F

    from brushbot.planners.greedy.proposals.closed_form import FINE_BLUR, closed_form_features

    fine = GainMap(16, 0.5)
    obs = torch.rand(3, 10, 64, 64, generator=torch.Generator().manual_seed(5))
    with torch.no_grad():
        got = fine.pixel_features(obs)
    want = F.avg_pool2d(closed_form_features(obs), FINE_BLUR, stride=1, padding=FINE_BLUR // 2,
                        count_include_pad=False)
    assert torch.allclose(got, want, atol=1e-6)


@settings(max_examples=60, deadline=None)
@given(st.floats(0.0, 1.0), st.floats(0.0, 1.0), st.floats(0.0, 1.0), st.floats(0.0, 0.4))
def test_a_chord_keeps_the_part_on_the_paper(x, y, turn, half):
    """The part kept lies on the paper, on the chord, and is all of it where the chord fits."""
    from brushbot.planners.actions import chord_on_paper

    mid = torch.tensor([x, y], dtype=torch.float64)
    unit = torch.tensor([math.cos(2 * math.pi * turn), math.sin(2 * math.pi * turn)], dtype=torch.float64)
    h = torch.tensor([half], dtype=torch.float64)
    start, length = chord_on_paper(mid, unit, h)
    end = start + unit * length
    for p in (start, end):
        assert bool(((p >= -1e-9) & (p <= 1 + 1e-9)).all())
        off = p - mid  # on the chord's line, within it
        assert abs(float(off[0] * unit[1] - off[1] * unit[0])) < 1e-9 and float(off.norm()) <= half + 1e-9
    a, b = mid - unit * half, mid + unit * half
    fits = bool(((a >= 0) & (a <= 1) & (b >= 0) & (b <= 1)).all())
    assert float(length[0]) <= 2 * half + 1e-9
    if fits:
        assert torch.allclose(start, a) and abs(float(length[0]) - 2 * half) < 1e-9


def test_canvas_features_are_the_pixels_sums_pooled_and_blurred():
    """At the observation's own size they are the observation's closed-form features as a fine
    map blurs them; at twice its size, those of the full canvas averaged over 2 × 2 pixels first."""
    import torch.nn.functional as F

    from brushbot.planners.greedy.proposals.closed_form import box_blur, closed_form_features
    from brushbot.planners.greedy.proposals.painting import TargetFeatures

    torch.manual_seed(1)
    canvas, target, mask = torch.rand(2, 3, 64, 64), torch.rand(2, 3, 64, 64), torch.rand(2, 1, 64, 64)
    obs = torch.cat([canvas, target, torch.zeros(2, 3, 64, 64), mask], 1)
    fine = GainMap(16, 0.5)
    at64 = TargetFeatures(target, mask, 64, "cm-l2").at(canvas, False).phi
    assert torch.allclose(at64, fine.pixel_features(obs), atol=1e-6)
    want = F.avg_pool2d(closed_form_features(obs), 2)
    blur = box_blur(32, "cpu")
    assert torch.allclose(TargetFeatures(target, mask, 32, "cm-l2").at(canvas, False).phi, blur @ want @ blur.t(),
                          atol=1e-6)


def test_a_stroke_past_the_border_is_rated_as_painted():
    """A light band along the top edge of a black canvas, and a long stroke along it centred in
    the corner cell, so that 7 of its 16 samples lie off the picture: its rating matches the
    exact gain of the part that gets painted (the samples off the picture once darkened its
    colour by 7/16)."""
    from brushbot.agent.observation import EnvSpec, observe

    target = torch.zeros(1, 3, 128, 128)
    target[..., :6, :] = 0.9
    canvas = torch.zeros(1, 3, 128, 128)
    obs = observe(canvas, target, torch.zeros(1), EnvSpec())
    cell, along = torch.tensor([[0]]), torch.tensor([[0]])  # the corner cell; bin 0: along x, longest
    with torch.no_grad():
        fine = GainMap(16, 0.5)
        rated = fine.rate(fine.pixel_features(obs))[0, 0, 0, 0]
    exact = gain_targets(cell, along, canvas, target, None, "l2", Brush(), 16)[0, 0]
    assert 0.9 < float(rated / exact) < 1.1


def test_a_neutral_head_is_skipped_at_paint_time_with_the_same_strokes():
    """A refined actor whose head's output layer is zero paints as proposed whatever it sees, so
    painting (no gradients) skips computing its input; training (gradients) does not."""
    torch.manual_seed(0)
    actor = Actor(5, 16, 64, 10, placement="refined")
    obs = torch.rand(2, 10, 64, 64)
    assert not actor.head_acts()
    calls = []
    real = actor._features
    actor._features = lambda x: calls.append(1) or real(x)
    with torch.no_grad():
        skipped = actor(obs)
    assert not calls
    full = actor(obs)  # with gradients: computed, the same strokes
    assert calls and torch.allclose(skipped, full.detach(), atol=1e-6)
    torch.nn.init.normal_(actor.head[2].weight, std=0.1)
    assert actor.head_acts()
    with torch.no_grad():
        assert not torch.allclose(actor(obs), skipped)


def test_a_neutral_fine_map_paints_the_same_without_refreshing_its_observation(monkeypatch):
    """A refined actor with a neutral head reads only the painting's full-resolution features, so
    the rollout skips refreshing its observation: the same strokes as when it is refreshed every
    bundle."""
    from brushbot.agent.observation import EnvSpec
    from brushbot.planners.bundles.rollout import rollout

    torch.manual_seed(0)
    spec = EnvSpec(use_mask=True, max_steps=6)
    actor = Actor(5, 16, 64, spec.actor_channels, placement="refined")
    y, mask = torch.rand(2, 3, 128, 128), torch.rand(2, 1, 128, 128)
    with torch.no_grad():
        assert not actor.reads_observation(object())
        skipped, _, canvas = rollout(actor, y, spec, reward="cm-l1", masks=mask, exact_from=10)
    monkeypatch.setattr(Actor, "reads_observation", lambda self, view: True)
    refreshed, _, again = rollout(actor, y, spec, reward="cm-l1", masks=mask, exact_from=10)
    assert torch.equal(skipped, refreshed) and torch.equal(canvas, again)
    torch.nn.init.normal_(actor.head[2].weight, std=0.1)
    with torch.no_grad():
        monkeypatch.undo()
        assert actor.reads_observation(object())  # a head that acts sees the observation


def test_a_paintings_gain_map_reads_only_its_error_anew():
    """Rating a painting's features keeps the target's part of every line's gain from bundle to
    bundle: the same map as rating all nine channels, on two canvases of one painting."""
    from brushbot.planners.greedy.proposals.painting import TargetFeatures

    torch.manual_seed(9)
    target, mask = torch.rand(2, 3, 128, 128), torch.rand(2, 1, 128, 128)
    fine = GainMap(16, 0.5)
    painting = TargetFeatures(target, mask, 64, "cm-l2")
    for canvas in (torch.ones(2, 3, 128, 128), torch.rand(2, 3, 128, 128)):
        view = painting.at(canvas, False)
        assert torch.allclose(fine.rate(view.phi, view), fine.rate(view.phi.clone()), rtol=1e-5, atol=1e-4)
    one = TargetFeatures(target[1:], mask[1:], 64, "cm-l2").at(canvas[1:], False)
    assert torch.allclose(fine.rate(one.phi, one), fine.rate(one.phi.clone()), rtol=1e-5, atol=1e-4)


def _proposal_ctrl(cell: int, b: int, max_length: float) -> torch.Tensor:
    """Control points ``(1, 3, 2)`` of the straight map proposal of bin ``b`` centred on ``cell``."""
    turn, length = bin_turn_length(torch.tensor([b]))
    theta = turn * (2 * torch.pi)
    unit = torch.cat([theta.cos(), theta.sin()], -1)
    start, chord = chord_on_paper(cell_centres(16, "cpu")[[cell]], unit, length * (max_length / 2))
    end = start + chord * unit
    return torch.stack([start, (start + end) / 2, end], -2)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 255), st.integers(0, BINS - 1))
def test_a_proposal_is_its_own_nearest_proposal(cell, b):
    """A map proposal well inside the paper (its whole chord drawn) maps back to its cell and bin."""
    max_length = Brush().max_length
    cy, cx = divmod(cell, 16)
    half = LENGTHS[b % len(LENGTHS)] * max_length / 2
    centre = torch.tensor([(cx + 0.5) / 16, (cy + 0.5) / 16])
    if ((centre - half) < 0).any() or ((centre + half) > 1).any():
        return  # clipped at the border: a shorter chord, another length bin
    cells, bins = nearest_proposals(_proposal_ctrl(cell, b, max_length), 16, max_length)
    assert (cells.item(), bins.item()) == (cell, b)


def test_a_stroke_and_its_reverse_are_the_same_proposal():
    ctrl = torch.tensor([[[0.2, 0.3], [0.35, 0.4], [0.5, 0.5]]])
    assert nearest_proposals(ctrl, 16, 0.5) == nearest_proposals(ctrl.flip(-2), 16, 0.5)


def test_a_picks_refined_gain_is_what_painting_its_refined_stroke_gains(one_thread):
    """``refined_gains`` rates a pick by the stroke ``refine`` paints for it, exactly."""
    from brushbot.planners.greedy.proposals.painting import TargetFeatures
    from brushbot.render.straight import paint_pixels

    g = torch.Generator().manual_seed(4)
    target = torch.nn.functional.interpolate(torch.rand(1, 3, 4, 4, generator=g), size=64, mode="bilinear")
    canvas = blank(1, 64, 64)
    view = TargetFeatures(target, None, 64, "l2").at(canvas, True)
    prop = GainMap(16, Brush().max_length)
    phi = prop.pixel_features(None, view)
    cells, bins = torch.tensor([[17, 100, 200]]), torch.tensor([[0, 9, 30]])
    refined = prop.refined_gains(phi, cells, bins, view)
    *_, chosen = prop.refine(phi, cells, bins, view)
    for i in range(3):
        painted = paint_pixels(canvas, chosen.pixel[:, i:i + 1], chosen.alpha[:, i:i + 1], chosen.colour[:, i:i + 1])
        gain = float(((canvas - target) ** 2).sum() - ((painted - target) ** 2).sum())
        assert math.isclose(float(refined[0, i]), gain, rel_tol=1e-3, abs_tol=1e-4)


