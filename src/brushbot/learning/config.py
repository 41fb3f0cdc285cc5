"""The trainer's configuration: one typed dataclass per concern, one help line per field.

As CleanRL's ``Args``: every default lives here and only here; ``brushbot train`` builds one
option per field (``cli/config_options.py``), so the command and the library cannot disagree.
Torch is imported only when a config is checked or used, not to build the command line.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from brushbot.core.brush import Brush
from brushbot.core.errors import InputError
from brushbot.core.options import option, required

if TYPE_CHECKING:
    from brushbot.agent.observation import EnvSpec


def check_device(device: str) -> None:
    """A ``--device`` value: cpu, cuda or cuda:N."""
    if not re.fullmatch(r"cpu|cuda(:\d+)?", device):
        raise InputError(f"unknown device {device!r}; choose cpu, cuda or cuda:N")


@dataclass
class TrainConfig:
    reward: str = option("cm-l1", "Loss the reward is built on: gan, l2, l1, cm-l2 or cm-l1.")
    seed: int = option(0, "Seeds every random choice (images, noise, minibatches).")
    canvas_size: int = option(64, "Resolution the environment paints at during training (128: as it paints at "
                                  "128²; ~1.4× the time per update).", min=32, max=256)
    obs_size: int = option(64, "Resolution of the actor's and critic's observations.", min=16)
    strokes_per_step: int = option(5, "Strokes in one action bundle (LearningToPaint: 5).", min=1)
    max_steps: int = option(40, "Bundles per episode: 40 × 5 = 200 strokes.", min=1)
    envs: int = option(32, "Paintings advanced in parallel.", min=1)
    batch: int = option(32, "Minibatch size of an update.", min=2)
    updates_per_step: int = option(1, "Gradient updates per environment step.", min=1)
    buffer: int = option(20_000, "Replay capacity (transitions).", min=1)
    warmup: int = option(2_000, "Transitions collected before learning starts.", min=1)
    gamma: float = option(0.95 ** 5, "Discount per bundle (LearningToPaint: 0.95⁵).", min=0.0, max=1.0)
    tau: float = option(0.001, "Soft update rate of the target networks.", min=0.0, max=1.0)
    lr_actor: float = option(2e-4, "Actor learning rate (fine-tuning a converged policy: 5e-5).", min=0.0)
    lr_critic: float = option(1e-3, "Critic learning rate.", min=0.0)
    reward_scale: float | None = option(None, "Reward multiplier [default: 100 for pixel losses, which change by "
                                              "~1e-2 per step; 1 for gan, whose scores are of order 1].")
    noise: float = option(0.03, "Std of the exploration noise on actions.", min=0.0)
    logit_penalty: float = option(0.01, "Weight of mean(logit²) in the actor loss: keeps the action sigmoids out "
                                        "of saturation.", min=0.0)
    critic_warmup: int = option(2_000, "Updates during which the actor follows the exact reward gradient alone "
                                       "while the critic learns (fine-tunes: 300).", min=0)
    finish_sharpness: float | None = option(None, "Structure placement: cell-choice sharpness from half the "
                                                  "horizon on [default: the trained 2 throughout].", min=0.0)
    explore: float = option(0.1, "Refined placement: Gumbel noise on its choice of proposals while training, as a "
                                 "fraction of the map's best gain (0 = the greedy choice it paints with).", min=0.0)
    width: int = option(16, "Base channel count of the networks.", min=8)
    placement: str = option("refined", "How the actor places strokes: refined (closed-form proposals, refined by "
                                       "local rounds, that the head refines) or structure (error-drawn cells, "
                                       "strokes turned relative to the target's isophotes).")
    val_every: int = option(500, "Updates between validations.", min=1)
    val_images: int = option(64, "Validation images (painted at 128²).", min=1)
    checkpoint_every: int = option(500, "Updates between checkpoints (one is also written at the end).", min=1)
    device: str = option("cpu", "cpu, cuda or cuda:N: where this command trains (a resumed run goes on there; "
                                "benchmarks/gpu_train_check.sh checks the GPU path).")
    use_mask: bool | None = option(None, "Give actor and critic the content mask [default: for cm rewards].")
    brush: Brush = field(default_factory=Brush, metadata={"cli": False})

    def __post_init__(self) -> None:
        from brushbot.agent.placement import PLACEMENTS  # torch: not needed to build the CLI
        from brushbot.objectives.losses import reward_names

        if self.reward not in reward_names():
            raise InputError(f"unknown reward {self.reward!r}; choose from {', '.join(reward_names())}")
        if self.placement == "shortlist":
            raise InputError("the shortlist placement's ranker is trained by `brushbot distill`, not by DDPG")
        if self.placement not in PLACEMENTS:
            raise InputError(f"unknown placement {self.placement!r}; choose from {', '.join(PLACEMENTS)}")
        check_device(self.device)

    @property
    def spec(self) -> EnvSpec:
        from brushbot.agent.observation import EnvSpec
        from brushbot.objectives.losses import uses_mask

        use = uses_mask(self.reward) if self.use_mask is None else self.use_mask
        return EnvSpec(self.brush, self.strokes_per_step, self.max_steps, self.obs_size, use)


@dataclass
class RunConfig:
    """Where a run's data comes from, where it goes and how long it lasts."""

    data: Path = required("Folder of training images.")
    val: Path = required("Folder of validation images.")
    output: Path = option(Path("runs/train"), "Run folder (checkpoints, log, policy).", flags=("-o",))
    minutes: float = option(90.0, "Wall-clock training budget.", min=0.1)
    updates: int | None = option(None, "Stop after this many updates instead.", min=1)
    resume: bool = option(False, "Continue the run in --output.")
    init: Path | None = option(None, "Start from this policy or checkpoint (fine-tuning).")
    limit: int | None = option(None, "Use only the first N training images.", min=1)


@dataclass
class DistillConfig:
    """How ``brushbot distill`` trains a shortlist policy's ranker (``learning/distill.py``)."""

    reward: str = option("l2", "Loss the labels' exact gains are measured by: l2, l1, cm-l2 or cm-l1.")
    strokes: int = option(200, "Strokes of each training painting: the horizon the ranker learns to choose in.",
                          min=1)
    paintings: int = option(192, "Training images painted (and their states labelled) per round.", min=2)
    rounds: int = option(2, "Collection rounds: the first paints with the map's own picks (the greedy planner), "
                            "each further one new images with the ranker trained so far (DAgger).", min=1)
    epochs: int = option(12, "Passes over the labelled states per training of the ranker.", min=1)
    lr: float = option(1e-3, "Adam learning rate (0.3 of it for the last 30 % of the epochs).", min=0.0)
    batch: int = option(64, "States per minibatch.", min=1)
    hold_every: int = option(10, "Every N-th painting's states are held out to measure the ranking by.", min=2)
    seed: int = option(0, "Seeds the ranker's initialisation and the minibatches.")
    device: str = option("cpu", "cpu, cuda or cuda:N: where the paintings are painted and labelled and the ranker "
                                "trained (the labelled states are kept on the CPU).")
    brush: Brush = field(default_factory=Brush, metadata={"cli": False})

    def __post_init__(self) -> None:
        from brushbot.objectives.losses import pixel_losses

        check_device(self.device)

        if self.reward not in pixel_losses():
            choices = ", ".join(pixel_losses())
            raise InputError(f"--reward {self.reward!r}: a shortlist ranker is distilled for {choices} "
                             "(the gan reward has no exact per-stroke gain to label with)")


@dataclass
class DistillRunConfig:
    """Where ``brushbot distill`` reads images and writes its run."""

    data: Path = required("Folder of training images.")
    output: Path = option(Path("runs/distill"), "Run folder (labelled states, log, policy).", flags=("-o",))
