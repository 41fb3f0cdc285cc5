"""Model-based DDPG for painting (after LearningToPaint), readable top to bottom.

The critic estimates the value of what follows a transition, V(c_t, c_{t+1}, y, t+1); the actor
maximises r(s, a) + V(s, trans(s, a)) with the gradient flowing through the differentiable
renderer, the reward and the critic. Target networks with soft updates, a bounded replay buffer,
explicit seeding: given the seed and device a run is reproducible, also across --resume (on a GPU
under ``torch.use_deterministic_algorithms``: CUDA's default atomic adds sum in any order).

Everything a step touches lives on ``cfg.device``: networks, images and masks, the replay buffer,
the parallel canvases and the one generator every random choice is drawn from (a plain CPU
generator on the CPU), so no step copies between devices. A checkpoint holds CPU tensors only,
so it resumes on either device.
"""

from __future__ import annotations

import copy
import time
from collections.abc import Callable
from dataclasses import asdict

import torch
import torch.nn.functional as F

from brushbot.agent.actor import Actor
from brushbot.agent.observation import observe
from brushbot.agent.placement.structure import TRAINED_SHARPNESS
from brushbot.learning.config import TrainConfig
from brushbot.learning.critic import Critic
from brushbot.learning.env import critic_input, transition
from brushbot.learning.replay import ReplayBuffer
from brushbot.objectives.discriminator import Discriminator, discriminator_step
from brushbot.objectives.losses import Objective, reward
from brushbot.planners.bundles.rollout import finishing, mse_curve, paint_settings
from brushbot.render.raster import blank


def on_cpu(tree):
    """``tree`` (dicts, lists, tuples of tensors and other values) with every tensor on the CPU
    (CPU tensors as they are)."""
    if isinstance(tree, torch.Tensor):
        return tree.cpu()
    if isinstance(tree, dict):
        return {k: on_cpu(v) for k, v in tree.items()}
    if isinstance(tree, (list, tuple)):
        return type(tree)(on_cpu(v) for v in tree)
    return tree


def soft_update(target: torch.nn.Module, source: torch.nn.Module, tau: float) -> None:
    with torch.no_grad():
        for tp, sp in zip(target.parameters(), source.parameters(), strict=True):
            tp.lerp_(sp, tau)
        for tb, sb in zip(target.buffers(), source.buffers(), strict=True):
            tb.copy_(sb)


class Trainer:
    """Holds the whole training state; :meth:`train` runs until a deadline or an update count."""

    def __init__(self, cfg: TrainConfig, images: torch.Tensor, masks: torch.Tensor | None,
                 val_images: torch.Tensor, val_masks: torch.Tensor | None = None) -> None:
        self.cfg = cfg
        self.device = dev = torch.device(cfg.device)
        torch.manual_seed(cfg.seed)
        self.gen = torch.Generator(device=dev).manual_seed(cfg.seed)
        self.images = images.to(dev)  # uint8 (N, 3, S, S) at canvas_size
        self.masks = None if masks is None else masks.to(dev)  # float (N, 1, S, S) or None
        self.val = val_images.to(dev)  # float (V, 3, 128, 128)
        # (V, 1, 128, 128) when the policy sees masks
        self.val_masks = None if val_masks is None else val_masks.to(dev)
        self.spec = cfg.spec
        self.actor = Actor(cfg.strokes_per_step, cfg.width, cfg.obs_size, self.spec.actor_channels,
                           placement=cfg.placement, max_length=cfg.brush.max_length).to(dev)
        self.critic = Critic(cfg.width, cfg.obs_size, self.spec.critic_channels).to(dev)
        self.actor_t = copy.deepcopy(self.actor)
        self.critic_t = copy.deepcopy(self.critic)
        self.opt_a = torch.optim.Adam(self.actor.parameters(), lr=cfg.lr_actor)
        self.opt_c = torch.optim.Adam(self.critic.parameters(), lr=cfg.lr_critic)
        self.disc = Discriminator().to(dev) if reward(cfg.reward).critic is not None else None
        self.opt_d = (torch.optim.Adam(self.disc.parameters(), lr=3e-4, betas=(0.5, 0.999))
                      if self.disc is not None else None)
        self.objective = Objective(cfg.reward, self.disc)
        self.buffer = ReplayBuffer(cfg.buffer, cfg.canvas_size, cfg.strokes_per_step, 6, device=dev)
        self.updates = 0
        self.progress_fraction = 0.0  # of the run's budget; drives the learning-rate schedule
        self.env_steps = 0
        self.elapsed = 0.0
        self.history: list[dict] = []
        self._reset_envs()

    # --- environment -------------------------------------------------------------------------
    def _reset_envs(self) -> None:
        c = self.cfg
        self.env_target = torch.randint(len(self.images), (c.envs,), generator=self.gen, device=self.device)
        self.env_canvas = blank(c.envs, c.canvas_size, c.canvas_size, device=self.device)
        self.env_t = 0

    def _targets(self, idx: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor | None]:
        y = self.images[idx].float() / 255
        m = self.masks[idx] if self.masks is not None else None
        return y, m

    @property
    def reward_scale(self) -> float:
        if self.cfg.reward_scale is not None:
            return self.cfg.reward_scale
        return reward(self.cfg.reward).training_scale

    def _scaled_reward(self, c0, c1, y, m) -> torch.Tensor:
        return self.objective.reward(c0, c1, y, m) * self.reward_scale

    def _sharpness(self, step: torch.Tensor) -> torch.Tensor | None:
        """Per-painting cell-choice sharpness ``(B, 1, 1)`` for these steps, or None (trained)."""
        late = self.cfg.finish_sharpness
        if late is None:
            return None
        s = torch.where(finishing(step, self.spec), late, TRAINED_SHARPNESS)
        return s.float().view(-1, 1, 1)

    @torch.no_grad()
    def collect(self) -> None:
        """Advance every parallel painting by one bundle with exploration noise."""
        c = self.cfg
        y, m = self._targets(self.env_target)
        step = torch.full((c.envs,), self.env_t, device=self.device)
        self.actor.eval()
        a = self.actor(observe(self.env_canvas, y, step, self.spec, m), generator=self.gen,
                       sharpness=self._sharpness(step), explore=c.explore)
        self.actor.train()
        a = (a + c.noise * torch.randn(a.shape, generator=self.gen, device=a.device)).clamp(0, 1)
        new = transition(self.env_canvas, y, a, self.spec)
        self.buffer.add(self.env_canvas, new, self.env_target, step, a)
        self.env_canvas = new
        self.env_t += 1
        self.env_steps += c.envs
        if self.env_t >= c.max_steps:
            self._reset_envs()

    # --- learning ----------------------------------------------------------------------------
    def update(self) -> dict[str, float]:
        c = self.cfg
        c0, c1, idx, t, a = self.buffer.sample(c.batch, self.gen)
        y, m = self._targets(idx)
        with torch.no_grad():  # critic target: γ · (r' + V'(s', π'(s'))) unless the episode ended
            a1 = self.actor_t(observe(c1, y, t + 1, self.spec, m), generator=self.gen,
                              sharpness=self._sharpness(t + 1))
            c2 = transition(c1, y, a1, self.spec)
            q_next = (self.critic_t(critic_input(c1, c2, y, t + 2, self.spec, m))
                      + self._scaled_reward(c1, c2, y, m))
            done = (t + 1 >= c.max_steps).float()
            target_v = c.gamma * (1.0 - done) * q_next
        v = self.critic(critic_input(c0, c1, y, t + 1, self.spec, m))
        critic_loss = F.mse_loss(v, target_v)
        self.opt_c.zero_grad(set_to_none=True)
        critic_loss.backward()
        self.opt_c.step()

        # actor: maximise r(s, π(s)) + V(s, trans(s, π(s))) through renderer, reward and critic
        obs0 = observe(c0, y, t, self.spec, m)
        a_pi, logits = self.actor(obs0, with_logits=True, generator=self.gen, sharpness=self._sharpness(t),
                                  explore=c.explore)
        c1_pi = transition(c0, y, a_pi, self.spec)
        r_pi = self._scaled_reward(c0, c1_pi, y, m)
        q_pi = r_pi
        if self.updates >= c.critic_warmup:
            q_pi = q_pi + self.critic(critic_input(c0, c1_pi, y, t + 1, self.spec, m))
        actor_loss = -q_pi.mean() + c.logit_penalty * logits.pow(2).mean()
        self.opt_a.zero_grad(set_to_none=True)
        actor_loss.backward()
        self.opt_a.step()

        soft_update(self.actor_t, self.actor, c.tau)
        soft_update(self.critic_t, self.critic, c.tau)
        d_loss = 0.0
        if self.disc is not None and self.opt_d is not None:
            d_loss = discriminator_step(self.disc, self.opt_d, c1, y, self.gen)
        self.updates += 1
        self._schedule()
        return {"critic_loss": float(critic_loss.detach()), "actor_q": float(q_pi.detach().mean()),
                "reward": float(r_pi.detach().mean()) / self.reward_scale, "d_loss": d_loss}

    def _schedule(self) -> None:
        """LearningToPaint's step schedule, in fractions of the run: ÷3 at 50 %, ÷10 at 80 %."""
        frac = self.progress_fraction
        scale = 1.0 if frac < 0.5 else (1 / 3 if frac < 0.8 else 0.1)
        for g in self.opt_a.param_groups:
            g["lr"] = self.cfg.lr_actor * scale
        for g in self.opt_c.param_groups:
            g["lr"] = self.cfg.lr_critic * scale

    @torch.no_grad()
    def validate(self, strokes: tuple[int, ...] = (10, 30, 100, 200)) -> dict[str, float]:
        """Plain MSE of the greedy policy on validation targets at 128² after N strokes, painted
        as ``brushbot paint`` paints (its bundle sizes, finishing sharpness and exact round), so
        the best policy of a run is the best as shipped."""
        settings = paint_settings(max(strokes), self.spec, self.actor.placement)
        curve = mse_curve(self.actor, self.val, self.spec, strokes, reward=self.cfg.reward, masks=self.val_masks,
                          **settings)
        return {f"val_mse_{n}": v for n, v in curve.items()}

    # --- the loop ----------------------------------------------------------------------------
    def train(self, seconds: float | None = None, max_updates: int | None = None,
              on_log: Callable[[dict], None] | None = None,
              on_checkpoint: Callable[[Trainer], None] | None = None,
              stop: Callable[[], bool] | None = None) -> None:
        c = self.cfg
        start = time.perf_counter() - self.elapsed
        budget_s = seconds
        while True:
            self.elapsed = time.perf_counter() - start
            if budget_s is not None:
                self.progress_fraction = min(1.0, self.elapsed / budget_s)
            elif max_updates:
                self.progress_fraction = min(1.0, self.updates / max_updates)
            if (budget_s is not None and self.elapsed >= budget_s) or (
                    max_updates is not None and self.updates >= max_updates) or (stop and stop()):
                break
            self.collect()
            if len(self.buffer) < min(c.warmup, c.buffer):
                continue
            for _ in range(c.updates_per_step):
                stats = self.update()
                if self.updates % c.val_every == 0:
                    stats.update(self.validate())
                    stats.update(updates=self.updates, env_steps=self.env_steps,
                                 seconds=round(time.perf_counter() - start, 1))
                    self.history.append(stats)
                    if on_log:
                        on_log(stats)
                elif on_log and self.updates % 20 == 0:
                    on_log({**stats, "updates": self.updates, "env_steps": self.env_steps,
                            "seconds": time.perf_counter() - start, "partial": True})
                if on_checkpoint and self.updates % c.checkpoint_every == 0:
                    self.elapsed = time.perf_counter() - start
                    on_checkpoint(self)
        self.elapsed = time.perf_counter() - start

    # --- checkpoints -------------------------------------------------------------------------
    def state_dict(self) -> dict:
        """The whole run, in CPU tensors (``gen_device``: where ``gen``'s state was drawn)."""
        state = {
            "config": {k: v for k, v in asdict(self.cfg).items() if k != "brush"},
            "brush": asdict(self.cfg.brush),
            "actor": self.actor.state_dict(), "critic": self.critic.state_dict(),
            "actor_t": self.actor_t.state_dict(), "critic_t": self.critic_t.state_dict(),
            "opt_a": self.opt_a.state_dict(), "opt_c": self.opt_c.state_dict(),
            "buffer": self.buffer.state_dict(), "updates": self.updates, "env_steps": self.env_steps,
            "elapsed": self.elapsed, "history": self.history, "gen": self.gen.get_state(),
            "gen_device": self.device.type,
            "torch_rng": torch.get_rng_state(), "env_target": self.env_target,
            "env_canvas": self.env_canvas, "env_t": self.env_t,
        }
        if self.disc is not None and self.opt_d is not None:
            state["disc"] = self.disc.state_dict()
            state["opt_d"] = self.opt_d.state_dict()
        return on_cpu(state)

    def load_state_dict(self, state: dict, weights_only: bool = False) -> None:
        """Restore a run; ``weights_only`` starts a fresh run (new reward) from its networks."""
        self.actor.load_state_dict(state["actor"])
        self.critic.load_state_dict(state["critic"])
        self.actor_t.load_state_dict(state["actor_t"])
        self.critic_t.load_state_dict(state["critic_t"])
        if weights_only:
            return
        self.opt_a.load_state_dict(state["opt_a"])
        self.opt_c.load_state_dict(state["opt_c"])
        self.buffer.load_state_dict(state["buffer"])
        self.updates, self.env_steps = state["updates"], state["env_steps"]
        self.elapsed, self.history = state["elapsed"], list(state["history"])
        if state.get("gen_device", "cpu") == self.device.type:
            self.gen.set_state(state["gen"])
        else:  # a CPU and a CUDA generator's states do not convert: a new stream, seeded by the run's point
            self.gen.manual_seed(self.cfg.seed + self.updates)
        torch.set_rng_state(state["torch_rng"])
        self.env_target, self.env_t = state["env_target"].to(self.device), state["env_t"]
        self.env_canvas = state["env_canvas"].to(self.device)
        if self.disc is not None and "disc" in state and self.opt_d is not None:
            self.disc.load_state_dict(state["disc"])
            self.opt_d.load_state_dict(state["opt_d"])
