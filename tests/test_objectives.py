import torch

from brushbot.objectives.discriminator import Discriminator, discriminator_step, gan_loss
from brushbot.objectives.losses import L1_CLIP, Objective, image_loss, mse


def batch(seed=0, b=4, s=16):
    g = torch.Generator().manual_seed(seed)
    return (torch.rand(b, 3, s, s, generator=g), torch.rand(b, 3, s, s, generator=g),
            torch.rand(b, 3, s, s, generator=g), torch.rand(b, 1, s, s, generator=g))


def test_losses_follow_the_papers_equations():
    c0, c1, y, m = batch()
    assert torch.allclose(image_loss("l2", c0, y), ((c0 - y) ** 2).flatten(1).mean(1))
    l1 = torch.minimum((c0 - y).abs(), torch.tensor(L1_CLIP))
    assert torch.allclose(image_loss("l1", c0, y), l1.flatten(1).mean(1))
    assert torch.allclose(image_loss("cm-l2", c0, y, m), ((c0 - y) ** 2 * m).flatten(1).mean(1))
    assert torch.allclose(image_loss("cm-l1", c0, y, m), (l1 * m).flatten(1).mean(1))
    assert L1_CLIP == 0.2


def test_rewards_are_per_sample_and_match_batches_of_one():
    c0, c1, y, m = batch(1)
    for name in ("l2", "l1", "cm-l2", "cm-l1"):
        obj = Objective(name)
        r = obj.reward(c0, c1, y, m)
        assert r.shape == (4,)
        for i in range(4):
            one = obj.reward(c0[i : i + 1], c1[i : i + 1], y[i : i + 1], m[i : i + 1])
            assert torch.allclose(one, r[i : i + 1], atol=1e-7)
        assert torch.allclose(r, image_loss(name, c0, y, m) - image_loss(name, c1, y, m))


def test_gan_reward_is_discriminator_improvement_and_per_sample():
    torch.manual_seed(0)
    d = Discriminator(width=8)
    c0, c1, y, _ = batch(2, s=32)
    obj = Objective("gan", d)
    r = obj.reward(c0, c1, y, None)
    assert torch.allclose(r, d(y, c1) - d(y, c0), atol=1e-6)
    assert torch.allclose(obj.reward(c0[:1], c1[:1], y[:1], None), r[:1], atol=1e-6)
    assert torch.allclose(gan_loss(d, c0, y), 1 - d(y, c0))


def test_discriminator_learns_to_tell_canvas_from_target():
    torch.manual_seed(0)
    d = Discriminator(width=8)
    opt = torch.optim.Adam(d.parameters(), lr=3e-4, betas=(0.5, 0.999))
    y = torch.rand(8, 3, 32, 32)
    blank = torch.ones_like(y)
    before = (d(y, y) - d(y, blank)).mean().item()
    for _ in range(30):
        discriminator_step(d, opt, blank, y)
    assert (d(y, y) - d(y, blank)).mean().item() > before + 0.1


def test_mse_is_the_l2_loss():
    c0, _, y, _ = batch()
    assert torch.allclose(mse(c0, y), image_loss("l2", c0, y))
