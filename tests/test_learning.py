import os

import pytest
import torch

from brushbot.agent.actor import Actor
from brushbot.agent.observation import EnvSpec, observe
from brushbot.agent.policy_file import load_policy, save_policy
from brushbot.learning.config import TrainConfig
from brushbot.learning.critic import Critic
from brushbot.learning.ddpg import Trainer
from brushbot.objectives.losses import mse
from brushbot.planners.bundles.rollout import rollout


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


#: Where the tiny trainers train: the CPU, or a GPU when set (``benchmarks/gpu_train_check.py``).
TEST_DEVICE = os.environ.get("BRUSHBOT_TEST_DEVICE", "cpu")


def tiny_config(**kw):
    base = dict(reward="l2", envs=4, batch=4, warmup=8, buffer=256, max_steps=4, val_every=10**9,
                val_images=2, checkpoint_every=10**9, critic_warmup=2, width=8, placement="structure",
                device=TEST_DEVICE)
    base.update(kw)
    return TrainConfig(**base)


def make_trainer(cfg, n=12):
    imgs = (faces(n) * 255).to(torch.uint8)
    val = torch.nn.functional.interpolate(faces(2, seed=9), size=128)
    masks = torch.rand(n, 1, 64, 64) if cfg.spec.use_mask else None
    val_masks = torch.rand(2, 1, 128, 128) if cfg.spec.use_mask else None
    return Trainer(cfg, imgs, masks, val, val_masks)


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
    before = mse(rollout(t.actor, fixed, t.spec, reward="l2")[2], fixed).mean().item()
    t.train(max_updates=60)
    after = mse(rollout(t.actor, fixed, t.spec, reward="l2")[2], fixed).mean().item()
    print(f"mse before {before:.4f} after {after:.4f}")
    assert after < 0.9 * before


@pytest.fixture
def deterministic():
    """On a GPU, CUDA's own deterministic kernels (its default atomic adds, in gather's backward for
    one, sum in any order); an operation that has none raises, naming itself. Nothing on the CPU."""
    if not TEST_DEVICE.startswith("cuda"):
        yield
        return
    torch.use_deterministic_algorithms(True)  # cuBLAS: CUBLAS_WORKSPACE_CONFIG=:4096:8, set before CUDA starts
    yield
    torch.use_deterministic_algorithms(False)


def test_checkpoint_then_resume_equals_an_uninterrupted_run(deterministic):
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
    ctrl, rgb, canvas = rollout(pol.actor, y, pol.spec, reward=pol.reward, steps=3, masks=torch.rand(2, 1, 128, 128))
    assert ctrl.shape == (2, 15, 3, 2) and rgb.shape == (2, 15, 3) and canvas.shape == y.shape


def test_gan_training_step_runs_and_updates_the_discriminator():
    t = make_trainer(tiny_config(reward="gan"))
    before = [p.clone() for p in t.disc.parameters()]
    t.train(max_updates=2)
    assert any(not torch.equal(a, b) for a, b in zip(before, t.disc.parameters(), strict=True))


def test_training_can_use_the_finishing_sharpness():
    t = make_trainer(tiny_config(finish_sharpness=1.0))
    s = t._sharpness(torch.tensor([0, 1, 2, 3]))
    assert s.shape == (4, 1, 1) and s.flatten().tolist() == [2.0, 2.0, 1.0, 1.0]
    assert make_trainer(tiny_config())._sharpness(torch.tensor([3])) is None
    t.train(max_updates=3)  # collects and updates with per-painting sharpness
    assert t.updates == 3


def test_policy_file_keeps_the_placement(tmp_path):
    from brushbot.agent.actor import Actor
    from brushbot.agent.observation import EnvSpec

    spec = EnvSpec()
    actor = Actor(5, 8, 64, spec.actor_channels, placement="structure").eval()
    save_policy(tmp_path / "s.pt", actor, spec, 8, "l2")
    loaded = load_policy(tmp_path / "s.pt").actor
    assert loaded.placement.name == "structure"
    obs = torch.rand(2, spec.actor_channels, 64, 64)
    with torch.no_grad():
        gen = torch.Generator()
        assert torch.equal(loaded(obs, generator=gen.manual_seed(1)), actor(obs, generator=gen.manual_seed(1)))
    save_policy(tmp_path / "r.pt", Actor(5, 8, 64, spec.actor_channels), spec, 8, "l2")
    assert load_policy(tmp_path / "r.pt").actor.placement.name == "refined"


def test_a_bundled_refined_policy_loads_and_a_learned_map_scale_is_refused(tmp_path):
    """The bundled refined files name their placement "direction" and carry the gain map's
    per-bin scale, all ones (nothing of the map is learned): they load; a scale that is not
    all ones would paint otherwise, so it is refused."""
    from brushbot.agent.actor import Actor
    from brushbot.agent.observation import EnvSpec
    from brushbot.core.errors import FormatError

    spec = EnvSpec(use_mask=True)
    save_policy(tmp_path / "p.pt", Actor(5, 8, 64, spec.actor_channels), spec, 8, "cm-l1")
    doc = torch.load(tmp_path / "p.pt", weights_only=True)
    doc["arch"]["direction"] = doc["arch"].pop("placement")
    doc["actor"]["propose.prior_scale"] = torch.ones(32)
    torch.save(doc, tmp_path / "p.pt")
    assert load_policy(tmp_path / "p.pt").actor.placement.name == "refined"
    doc["actor"]["propose.prior_scale"][3] = 2.0
    torch.save(doc, tmp_path / "p.pt")
    with pytest.raises(FormatError, match="scale"):
        load_policy(tmp_path / "p.pt")


def test_the_learning_rate_follows_the_schedule():
    t = make_trainer(tiny_config())
    for frac, scale in ((0.2, 1.0), (0.6, 1 / 3), (0.9, 0.1)):
        t.progress_fraction = frac
        t._schedule()
        assert t.opt_a.param_groups[0]["lr"] == pytest.approx(t.cfg.lr_actor * scale)
        assert t.opt_c.param_groups[0]["lr"] == pytest.approx(t.cfg.lr_critic * scale)


def test_a_refined_actor_starts_neutral_and_its_head_learns():
    """The refined head starts at exactly "as proposed" (a zero output layer) and training moves
    it; the closed-form gain map has no parameters."""
    t = make_trainer(tiny_config(reward="cm-l1", placement="refined"))
    assert not t.actor.head[2].weight.any() and not t.actor.head[2].bias.any()
    assert not list(t.actor.placement.parameters())
    t.train(max_updates=4)
    assert t.actor.head[2].weight.any()


def test_model_card_measures_as_trained_and_as_painted(tmp_path):
    """The card's two rows: the trained bundles throughout, and as `brushbot paint` paints
    (bigger bundles from stroke 30 on, the exact fine round from the first stroke): two
    different paintings from the start, measured at the same checkpoints."""
    from pathlib import Path

    from brushbot.core.image_io import save_png
    from model_card import STROKES, measure

    policy = Path(__file__).resolve().parents[1] / "weights" / "policies" / "l2.pt"
    if not policy.exists():
        pytest.skip("bundled l2 policy missing")
    gen = torch.Generator().manual_seed(0)
    for i in range(2):
        img = (torch.rand(64, 64, 3, generator=gen) * 255).to(torch.uint8).numpy()
        save_png(tmp_path / f"face{i}.png", img)
    (trained, _), (painted, _), (neutral, _) = measure(policy, tmp_path, 2, ("trained", "painted", "neutral"))
    assert sorted(trained) == sorted(painted) == sorted(neutral) == sorted(STROKES)
    assert trained[STROKES[0]] != painted[STROKES[0]]  # the exact round already picks the first strokes
    assert trained[200] != painted[200]
    assert neutral[200] != painted[200]  # l2's ranker acts: made neutral, it paints other strokes
    with pytest.raises(ValueError, match="unknown"):
        measure(policy, tmp_path, 2, ("sideways",))


def test_the_neutral_actor_outputs_one_half_and_leaves_the_policy_alone():
    from brushbot.agent.actor import neutral_actor

    t = make_trainer(tiny_config(reward="l2", placement="structure"))
    before = [p.clone() for p in t.actor.parameters()]
    twin = neutral_actor(t.actor)
    assert not twin.head_acts() and t.actor.head_acts()
    assert all(torch.equal(a, b) for a, b in zip(before, t.actor.parameters(), strict=True))
    obs = torch.rand(2, t.spec.actor_channels, 64, 64, device=t.device)
    with torch.enable_grad():  # the head is computed, not skipped
        _, logits = twin(obs, with_logits=True)
    assert torch.all(logits == 0)


def test_a_re_measured_card_keeps_everything_but_its_validation():
    from model_card import replace_validation

    card = ["# Policy", "", "## Training", "- command: x", "", "## Validation (old)", "| MSE | 1 |", "",
            "Painting all 2 images took 1 s.", "", "Lineage: kept."]
    fresh = ["# Policy", "## Training", "- command: ?", "## Validation (new)", "| MSE | 2 |", "| MSE as paint | 3 |",
             "", "Painting all 2 images took 2 s.", ""]
    got = replace_validation(card, fresh)
    assert got == ["# Policy", "", "## Training", "- command: x", "", "## Validation (new)", "| MSE | 2 |",
                   "| MSE as paint | 3 |", "", "Painting all 2 images took 2 s.", "", "Lineage: kept."]


def test_validation_measures_the_policy_as_brushbot_paint_paints_it():
    from brushbot.planners.bundles.rollout import paint_settings

    t = make_trainer(tiny_config(reward="l2", placement="refined"))
    got = t.validate()
    canvas = rollout(t.actor, t.val, t.spec, reward="l2", **paint_settings(200, t.spec, t.actor.placement))[2]
    assert set(got) == {"val_mse_10", "val_mse_30", "val_mse_100", "val_mse_200"}
    assert got["val_mse_200"] == pytest.approx(float(mse(canvas, t.val).mean()), rel=1e-6)
    assert got["val_mse_10"] > got["val_mse_30"] > got["val_mse_200"]
