import torch

from brushbot.core.brush import Brush
from brushbot.core.geometry import arc_length
from brushbot.learning.actions import decode, shorten
from brushbot.learning.ddpg import TrainConfig, Trainer
from brushbot.learning.env import EnvSpec, observe
from brushbot.learning.networks import Actor, Critic, select_cells
from brushbot.learning.policy_file import load_policy, save_policy
from brushbot.learning.rollout import rollout
from brushbot.objectives.losses import mse


def faces(n=12, size=64, seed=0):
    """Little synthetic 'portraits': a dark oval on a light ground, varied per image."""
    g = torch.Generator().manual_seed(seed)
    yy, xx = torch.meshgrid(torch.linspace(0, 1, size), torch.linspace(0, 1, size), indexing="ij")
    out = []
    for _ in range(n):
        cx, cy, r = (0.35 + 0.3 * torch.rand(3, generator=g)).tolist()
        skin = torch.rand(3, generator=g) * 0.5 + 0.3
        bg = torch.rand(3, generator=g) * 0.3 + 0.7
        inside = (((xx - cx) / (0.5 * r)) ** 2 + ((yy - cy) / (0.7 * r)) ** 2) < 1
        img = torch.where(inside, skin.view(3, 1, 1), bg.view(3, 1, 1))
        out.append(img)
    return torch.stack(out)


def tiny_config(**kw):
    base = dict(reward="l2", envs=4, batch=4, warmup=8, buffer=256, max_steps=4, val_every=10**9,
                val_images=2, checkpoint_every=10**9, critic_warmup=2, width=8)
    base.update(kw)
    return TrainConfig(**base)


def make_trainer(cfg, n=12):
    imgs = (faces(n) * 255).to(torch.uint8)
    val = torch.nn.functional.interpolate(faces(2, seed=9), size=128)
    masks = torch.rand(n, 1, 64, 64) if cfg.spec.use_mask else None
    t = Trainer(cfg, imgs, masks, val)
    if cfg.spec.use_mask:
        t.val_masks = torch.rand(2, 1, 128, 128)
    return t


def test_decoded_actions_are_strokes_a_brush_can_make():
    brush = Brush()
    a = torch.rand(500, 6, generator=torch.Generator().manual_seed(0))
    ctrl = decode(a, brush)
    assert ctrl.shape == (500, 3, 2)
    assert (arc_length(ctrl.numpy().astype("float64")) <= brush.max_length + 2e-3).all()
    assert (ctrl[:, 0] >= 0).all() and (ctrl[:, 0] <= 1).all()


def test_torch_shortening_matches_the_core_geometry():
    from brushbot.core.geometry import shorten as np_shorten

    ctrl = torch.tensor([[[0.0, 0.0], [1.5, 0.0], [0.0, 1.0]]], dtype=torch.float64)
    a = shorten(ctrl, 0.5).numpy()
    b = np_shorten(ctrl.numpy(), 0.5)
    assert abs(arc_length(a)[0] - 0.5) < 5e-3 and abs(arc_length(b)[0] - 0.5) < 1e-3


def test_cell_choice_is_distinct_and_follows_the_error():
    err = torch.zeros(2, 1, 64, 64)
    err[:, :, :16, :16] = 1.0  # only the top-left quarter is wrong
    cells = select_cells(err, 5, generator=torch.Generator().manual_seed(0))
    assert cells.shape == (2, 5)
    for row in cells:
        assert len(set(row.tolist())) == 5
    rows, cols = cells // 16, cells % 16
    assert (rows < 4).float().mean() > 0.5 and (cols < 4).float().mean() > 0.5


def test_networks_shapes_and_ranges():
    spec = EnvSpec()
    obs = observe(torch.ones(3, 3, 128, 128), torch.rand(3, 3, 128, 128), torch.tensor([0, 1, 2]), spec)
    assert obs.shape == (3, 9, 64, 64)
    a = Actor(width=8)(obs)
    assert a.shape == (3, 5, 6) and (a >= 0).all() and (a <= 1).all()
    v = Critic(width=8)(torch.rand(3, 12, 64, 64))
    assert v.shape == (3,)


def test_a_tiny_training_run_lowers_the_loss_on_fixed_images():
    torch.manual_seed(0)
    t = make_trainer(tiny_config(lr_actor=1e-3), n=4)
    fixed = t.images.float() / 255  # the training images themselves, at the training size
    before = mse(rollout(t.actor, fixed, t.spec)[2], fixed).mean().item()
    t.train(max_updates=60)
    after = mse(rollout(t.actor, fixed, t.spec)[2], fixed).mean().item()
    print(f"mse before {before:.4f} after {after:.4f}")
    assert after < 0.9 * before


def test_checkpoint_then_resume_equals_an_uninterrupted_run():
    cfg = tiny_config()
    straight = make_trainer(cfg)
    straight.train(max_updates=6)
    first = make_trainer(tiny_config())
    first.train(max_updates=6, stop=lambda: first.updates >= 3)  # interrupted half-way (Ctrl-C)
    state = first.state_dict()
    resumed = make_trainer(tiny_config())
    resumed.load_state_dict(state)
    resumed.train(max_updates=6)
    for a, b in zip(straight.actor.parameters(), resumed.actor.parameters(), strict=True):
        assert torch.equal(a, b)
    assert straight.updates == resumed.updates == 6


def test_policy_files_round_trip_and_run(tmp_path):
    t = make_trainer(tiny_config(reward="cm-l1"))
    assert t.spec.use_mask
    save_policy(tmp_path / "p.pt", t.actor, t.spec, 8, "cm-l1", {"note": "test"})
    pol = load_policy(tmp_path / "p.pt")
    assert pol.reward == "cm-l1" and pol.spec.use_mask and pol.meta["note"] == "test"
    y = torch.rand(2, 3, 128, 128)
    ctrl, rgb, canvas = rollout(pol.actor, y, pol.spec, steps=3, masks=torch.rand(2, 1, 128, 128))
    assert ctrl.shape == (2, 15, 3, 2) and rgb.shape == (2, 15, 3) and canvas.shape == y.shape


def test_gan_training_step_runs_and_updates_the_discriminator():
    t = make_trainer(tiny_config(reward="gan"))
    before = [p.clone() for p in t.disc.parameters()]
    t.train(max_updates=2)
    assert any(not torch.equal(a, b) for a, b in zip(before, t.disc.parameters(), strict=True))


def test_cell_neighbourhoods_match_unfold():
    import torch.nn.functional as F

    from brushbot.learning.networks import neighbourhoods

    feat = torch.randn(3, 8, 16, 16)
    cells = torch.tensor([[0, 15, 240, 255, 17]] * 3)
    patches = F.unfold(F.pad(feat, (1, 1, 1, 1)), 3).view(3, -1, 256)
    ref = patches.gather(2, cells[:, None, :].expand(-1, patches.shape[1], -1)).transpose(1, 2)
    assert torch.equal(neighbourhoods(feat, cells), ref)


def test_local_search_targets_are_never_worse_and_usually_better():
    from brushbot.learning.improve import improved_actions
    from brushbot.planners.scoring import stroke_gains

    target = faces(3)
    canvas = torch.ones_like(target)
    gen = torch.Generator().manual_seed(0)
    own = torch.rand(3, 5, 6, generator=gen)
    goal, lift = improved_actions(own, canvas, target, None, "l2", Brush(), 16, gen)
    assert goal.shape == own.shape and lift.shape == (3, 5)
    assert goal.min() >= 0 and goal.max() <= 1
    before, _ = stroke_gains(decode(own, Brush()), canvas, target, None, "l2", Brush())
    after, _ = stroke_gains(decode(goal, Brush()), canvas, target, None, "l2", Brush())
    assert torch.allclose(after - before, lift, atol=1e-3)
    assert (lift >= 0).all() and (lift > 0).float().mean() > 0.5


def test_training_with_the_local_search_target_runs_and_logs_the_lift():
    torch.manual_seed(0)
    t = make_trainer(tiny_config(improve_samples=4), n=4)
    t.train(max_updates=5)
    stats = t.update()
    assert stats["lift"] > 0


def test_cell_suppression_matches_a_plain_loop():
    """The cached neighbour table suppresses exactly the cells within SUPPRESS of each pick."""
    from brushbot.learning.networks import GRID, SUPPRESS

    err = torch.rand(3, 1, 64, 64)
    got = select_cells(err, 5, generator=torch.Generator().manual_seed(4))
    # reference: same Gumbel scores, neighbours masked cell by cell
    e = torch.nn.functional.avg_pool2d(err, 64 // GRID)[:, 0]
    u = torch.rand(e.shape, generator=torch.Generator().manual_seed(4)).clamp(1e-9, 1 - 1e-9)
    score = (2.0 * torch.log(e.clamp_min(1e-6)) - torch.log(-torch.log(u))).reshape(3, -1).tolist()
    for b in range(3):
        s = score[b]
        for i in range(5):
            best = max(range(GRID * GRID), key=lambda c: s[c])
            assert got[b, i].item() == best
            by, bx = divmod(best, GRID)
            for c in range(GRID * GRID):
                if abs(c // GRID - by) <= SUPPRESS and abs(c % GRID - bx) <= SUPPRESS:
                    s[c] = -1e9


def test_actor_features_are_its_modules_applied_in_order():
    """The actor's forward applies its layers as functions (fewer dispatches); it must compute what
    its ``local`` and ``context`` modules compute, so policy files keep their meaning."""
    torch.manual_seed(0)
    actor = Actor(in_ch=10).eval()
    x = torch.rand(2, 10, 64, 64)
    feat, ctx = actor._features(x)
    ref_feat = actor.local(x)
    assert torch.allclose(feat, ref_feat, atol=1e-6)
    assert torch.allclose(ctx, actor.context(ref_feat), atol=1e-6)


def test_refreshed_observation_equals_a_fresh_one():
    from brushbot.learning.env import refresh, static_obs

    spec = EnvSpec(use_mask=True)
    y, m = torch.rand(2, 3, 128, 128), torch.rand(2, 1, 128, 128)
    st = static_obs(y, spec, m)
    obs = observe(torch.ones(2, 3, 128, 128), y, torch.zeros(2), spec, static=st)
    canvas = torch.rand(2, 3, 128, 128)
    fresh = observe(canvas, y, torch.full((2,), 7), spec, static=st)
    assert torch.equal(refresh(obs, canvas, 7, spec), fresh)


def test_finishing_sharpness_changes_only_the_second_half():
    from brushbot.learning.rollout import finish_sharpness

    torch.manual_seed(0)
    spec = EnvSpec(max_steps=4)
    actor = Actor(in_ch=spec.actor_channels)
    y = torch.rand(2, 3, 64, 64)
    plain, _, _ = rollout(actor, y, spec, seed=1)
    soft, _, _ = rollout(actor, y, spec, seed=1, finish=0.0)
    half = spec.max_steps // 2 * spec.strokes_per_step
    assert torch.equal(plain[:, :half], soft[:, :half])
    assert not torch.equal(plain[:, half:], soft[:, half:])
    assert finish_sharpness(spec) is None and finish_sharpness(EnvSpec(use_mask=True)) == 1.0


def test_training_can_use_the_finishing_sharpness():
    t = make_trainer(tiny_config(finish_sharpness=1.0))
    s = t._sharpness(torch.tensor([0, 1, 2, 3]))
    assert s.shape == (4, 1, 1) and s.flatten().tolist() == [2.0, 2.0, 1.0, 1.0]
    assert make_trainer(tiny_config())._sharpness(torch.tensor([3])) is None
    t.train(max_updates=3)  # collects and updates with per-painting sharpness
    assert t.updates == 3
