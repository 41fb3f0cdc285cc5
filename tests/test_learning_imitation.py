"""Imitating the search planner (learning/imitation.py): states, labels, the ranking loss, training."""

import math

import pytest
import torch

from brushbot.agent.actor import Actor
from brushbot.agent.greedy import greedy_spec
from brushbot.agent.policy_file import load_policy
from brushbot.agent.proposals.bins import BINS
from brushbot.agent.rollout import paint_settings
from brushbot.core.brush import Brush
from brushbot.learning.config import ImitationConfig
from brushbot.learning.imitation import (
    Labelled,
    collect_states,
    label_states,
    ranker_inputs,
    ranking_loss,
    train_ranker,
)
from brushbot.learning.imitation_run import ImitationRun
from brushbot.planners.search import SearchPlanner


def _targets(n: int = 2) -> torch.Tensor:
    g = torch.Generator().manual_seed(5)
    x = torch.rand(n, 3, 4, 4, generator=g)
    return torch.nn.functional.interpolate(x, size=64, mode="bilinear", align_corners=False)


def _learned(spec) -> Actor:
    return Actor(5, 16, 64, spec.actor_channels, placement="learned", max_length=spec.brush.max_length)


def test_states_are_the_canvases_before_each_bundle(one_thread):
    spec = greedy_spec(Brush(), False)
    actor, ys = _learned(spec), _targets()
    states = collect_states(actor, ys, None, spec, "l2", 40)
    sizes = paint_settings(40, spec, actor.placement)["sizes"]
    assert len(states.size) == len(sizes) * len(ys) and int(states.size.sum()) == 40 * len(ys)
    assert (states.canvas[: len(ys)] == 255).all()  # the first bundle starts on white paper
    assert (states.canvas[len(ys):] < 255).any()
    assert states.image.tolist()[: 2 * len(ys)] == [0, 1, 0, 1]


def test_labels_are_the_search_planners_next_strokes_as_map_classes(one_thread):
    spec = greedy_spec(Brush(), False)
    actor, ys = _learned(spec), _targets()
    states = collect_states(actor, ys, None, spec, "l2", 20)
    labels = label_states(states, ys, None, spec, SearchPlanner("l2", candidates=16, rounds=1), most=3)
    assert labels.shape == (len(states.size), 3)
    assert ((labels >= 0) & (labels < BINS * 256)).all()
    obs, gains = ranker_inputs(states, actor, ys, None, spec, "l2")
    assert obs.shape == (len(states.size), spec.actor_channels, 64, 64)
    assert gains.shape == (len(states.size), BINS, 16, 16)


def test_the_ranking_loss_is_the_labels_mean_negative_log_probability():
    logits = torch.zeros(1, BINS, 16, 16)
    labels = torch.tensor([[7, -1]])
    assert math.isclose(float(ranking_loss(logits, labels)), math.log(BINS * 256), rel_tol=1e-5)
    logits.view(1, -1)[0, 7] = 20.0
    assert float(ranking_loss(logits, labels)) < 1e-3


def test_training_the_ranker_lowers_its_loss_on_search_labels(one_thread):
    torch.manual_seed(0)
    spec = greedy_spec(Brush(), False)
    actor, ys = _learned(spec), _targets()
    states = collect_states(actor, ys, None, spec, "l2", 20)
    labels = label_states(states, ys, None, spec, SearchPlanner("l2", candidates=16, rounds=1), most=3)
    data = Labelled(*ranker_inputs(states, actor, ys, None, spec, "l2"), labels)
    history = train_ranker(actor, data, epochs=30, lr=3e-3, batch=8)
    assert history[-1] < 0.8 * history[0]
    assert actor.placement.ranker.acts()


@pytest.mark.slow
def test_an_imitation_run_writes_its_policy_and_reuses_its_labels(tmp_path, one_thread):
    from PIL import Image

    for name, n in (("train", 2), ("val", 1)):
        (tmp_path / name).mkdir()
        for i in range(n):
            arr = (_targets(1)[0].permute(1, 2, 0).numpy() * 255).astype("uint8")
            Image.fromarray(arr[::-1] if i else arr).save(tmp_path / name / f"{i}.png")
    cfg = ImitationConfig(data=tmp_path / "train", val=tmp_path / "val", output=tmp_path / "run", reward="l2",
                          rounds=2, paintings=1, epochs=2, val_images=1)
    run = ImitationRun(cfg)
    run.run()
    out = tmp_path / "run"
    assert {p.name for p in out.iterdir()} >= {"labels-0.pt", "labels-1.pt", "policy.pt", "best-policy.pt", "log.csv"}
    assert [row["round"] for row in run.history] == [0, 1, 2]
    assert [row["states"] for row in run.history] == [0, 17, 34]
    policy = load_policy(out / "policy.pt")
    assert policy.actor.placement.name == "learned" and policy.actor.placement.ranker.acts()
    again = ImitationRun(cfg)
    labels = torch.load(out / "labels-1.pt", weights_only=True)["labels"]
    assert torch.equal(again.labels(1)[1], labels)  # read back, not searched again
