"""Distilling the exact search into the ranker: labels, loss, training and the command."""

import math

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from brushbot.agent.placement.shortlist import MAP_UNTIL, proposal_table
from brushbot.agent.ranker import Ranker
from brushbot.core.brush import Brush
from brushbot.learning.config import DistillConfig
from brushbot.learning.distill import held_out, ranking_loss, ranking_quality, train_ranker
from brushbot.learning.distill_data import collect
from brushbot.learning.distill_run import shortlist_actor
from brushbot.planners.greedy.painter import GreedyPainter, greedy_spec
from brushbot.planners.greedy.proposals.painting import TargetFeatures

SPEC = greedy_spec(Brush(), False)


def small_images(folder, n: int = 4):
    """``n`` smooth random 40-px images in ``folder``: enough for a run of two tiny rounds."""
    from PIL import Image

    folder.mkdir()
    g = torch.Generator().manual_seed(3)
    for i in range(n):
        pixels = torch.nn.functional.interpolate(torch.rand(1, 3, 4, 4, generator=g), size=40, mode="bilinear")
        Image.fromarray((pixels[0].permute(1, 2, 0).numpy() * 255).astype("uint8")).save(folder / f"{i}.png")
    return folder


@pytest.fixture(scope="module")
def labelled():
    """Two small paintings to 60 strokes: the states from MAP_UNTIL of the horizon on, labelled."""
    torch.set_num_threads(1)
    g = torch.Generator().manual_seed(0)
    targets = torch.nn.functional.interpolate(torch.rand(2, 3, 5, 5, generator=g), size=64, mode="bilinear")
    actor = shortlist_actor(DistillConfig(reward="l2"))
    data = collect(GreedyPainter(5, Brush()), actor.placement, targets, None, SPEC, "l2", 60, per_batch=2)
    return targets, actor, data


def test_the_states_are_those_the_ranker_chooses_in(labelled):
    _, _, data = labelled
    assert len(data) == 2 * 2  # bundles at strokes 50 and 55, of two paintings
    assert torch.all(data.obs[:, 6].float() >= MAP_UNTIL - 1e-3)
    assert data.painting.tolist() == [0, 1, 0, 1]
    assert data.classes.shape == data.refined.shape == (4, 8 * 256)


def test_a_label_is_the_refined_exact_gain_of_its_proposal(labelled):
    """Each label equals what the shortlist computes for that proposal alone."""
    targets, actor, data = labelled
    placement = actor.placement
    i = 3
    canvas = (data.obs[i:i + 1, 0:3].float() * 255).round() / 255  # the painting's uint8 canvas (64²)
    view = TargetFeatures(targets[1:2], None, 64, "l2").at(canvas, True)
    phi = placement.propose.pixel_features(None, view)
    gains = placement.propose.rate(phi, view)
    assert torch.allclose(data.gains[i:i + 1], gains, rtol=1e-4, atol=5e-5)  # float32 sums over batches of 2 and 1
    bins, cells = proposal_table(data.gains[i:i + 1])  # recomputed, near-tied lengths could swap
    pick = data.refined[i].topk(3).indices
    alone = placement.propose.refined_gains(phi, cells[:, pick], bins[:, pick], view)[0]
    assert torch.allclose(alone, data.refined[i, pick], rtol=1e-4, atol=1e-6)
    assert torch.equal((bins * 256 + cells)[0].int(), data.classes[i])


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000))
def test_the_loss_is_lowest_for_scores_ordered_as_the_gains(seed):
    g = torch.Generator().manual_seed(seed)
    refined = torch.rand(3, 40, generator=g)
    classes = torch.randperm(32 * 4, generator=g)[:40].expand(3, 40)
    ordered = torch.zeros(3, 32, 2, 2).flatten(1).scatter(1, classes, refined / 0.05).view(3, 32, 2, 2)
    reversed_ = torch.zeros(3, 32, 2, 2).flatten(1).scatter(1, classes, -refined / 0.05).view(3, 32, 2, 2)
    assert ranking_loss(ordered, classes, refined) < ranking_loss(reversed_, classes, refined)


def test_ranking_quality_reads_the_first_choices_gain(labelled):
    _, _, data = labelled
    oracle = torch.full((len(data), 32 * 256), -1e3).scatter(1, data.classes.long(), data.refined * 100)
    ranker = Ranker()
    ranker.forward = lambda obs, gains: oracle[: len(obs)].view(-1, 32, 16, 16)
    quality = ranking_quality(ranker, data)
    assert math.isclose(quality["top1"], 1.0, rel_tol=1e-6) and math.isclose(quality["listed"], 1.0, rel_tol=1e-6)


def test_training_lowers_the_loss_and_holds_out_whole_paintings(labelled):
    _, _, data = labelled
    assert held_out(data, 2).tolist() == [True, False, True, False]
    torch.manual_seed(0)
    ranker = Ranker()
    before = ranking_quality(ranker, data)["loss"]
    rows = train_ranker(ranker, data, epochs=4, lr=3e-3, batch=2, seed=0, hold_every=2)
    assert len(rows) == 5 and rows[0]["train_loss"] is None and not ranker.neutral()
    assert math.isclose(rows[0]["val_loss"], ranking_quality(Ranker(), data.subset(torch.tensor([0, 2])))["loss"],
                        rel_tol=1e-5)  # epoch 0: the neutral start
    assert rows[-1]["train_loss"] < rows[1]["train_loss"]
    assert ranking_quality(ranker, data)["loss"] < before


def test_distill_refuses_a_reward_with_no_exact_gain_and_a_missing_folder(tmp_path, capsys):
    from brushbot.cli.app import get_app
    from brushbot.cli.errors import run_guarded

    assert run_guarded(get_app(), ["distill", "--data", str(tmp_path), "--reward", "gan"]) == 2
    assert "gan reward" in capsys.readouterr().err
    assert run_guarded(get_app(), ["distill", "--data", str(tmp_path / "none"), "-o", str(tmp_path / "run")]) == 2
    assert "is not a folder of images" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


def test_a_distill_run_collects_its_rounds_trains_and_resumes(tmp_path):
    """Two rounds (the second painted by the first's policy), each round's states kept; a second
    run in the same folder reuses them and ends at the same ranker."""
    from brushbot.agent.policy_file import load_policy
    from brushbot.cli.app import get_app
    from brushbot.cli.errors import run_guarded

    data = small_images(tmp_path / "faces")
    args = ["distill", "--data", str(data), "-o", str(tmp_path / "run"), "--paintings", "2", "--rounds", "2",
            "--epochs", "1", "--strokes", "55", "--hold-every", "2", "--batch", "2"]
    assert run_guarded(get_app(), args) == 0
    run = tmp_path / "run"
    assert {p.name for p in run.iterdir()} >= {"states-1.pt", "states-2.pt", "policy.pt", "history.json", "curves.png"}
    pol = load_policy(run / "policy.pt")
    assert pol.actor.placement.name == "shortlist" and pol.reward == "l2" and not pol.actor.placement.ranker.neutral()
    assert [r["round"] for r in pol.meta["history"]] == [1, 1, 2, 2] and pol.meta["states"] == 4
    stamp = (run / "states-2.pt").stat().st_mtime_ns
    assert run_guarded(get_app(), args) == 0
    assert (run / "states-2.pt").stat().st_mtime_ns == stamp
    again = load_policy(run / "policy.pt").actor.placement.ranker.state_dict()
    for name, value in pol.actor.placement.ranker.state_dict().items():
        assert torch.equal(again[name], value), name
