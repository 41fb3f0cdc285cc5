"""Sharded runs in one process: finished shards reused, failures retried once then reported,
fingerprints stable across processes, the engine chosen as asked (with or without the extra)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from brushbot.cluster import engine as engines
from brushbot.cluster.config import ADDRESS_ENV, ClusterConfig
from brushbot.cluster.engine import SerialEngine, engine_for, open_engine, serial
from brushbot.cluster.fingerprint import fingerprint
from brushbot.cluster.run import Shard, ShardsFailed, require_all, run_shards
from brushbot.cluster.store import MemoryStore, ShardStore, safe_name
from brushbot.core.errors import InputError


class Flaky:
    """A shard function that records its calls and raises for the tasks it is told to, a given
    number of times each."""

    def __init__(self, fail: dict[int, int] | None = None) -> None:
        self.calls: list[int] = []
        self.fail = dict(fail or {})

    def __call__(self, task: int) -> dict[str, np.ndarray]:
        self.calls.append(task)
        if self.fail.get(task, 0) > 0:
            self.fail[task] -= 1
            raise ValueError(f"task {task} broke\n  (second line)")
        return {"square": np.array([task * task])}


def shards(n: int) -> list[Shard]:
    return [Shard(f"s{i}", i, units=i + 1) for i in range(n)]


def test_every_shard_runs_once_and_a_rerun_reuses_them_all(tmp_path: Path) -> None:
    store, fn, seen = ShardStore(tmp_path / "shards"), Flaky(), []
    run = run_shards(fn, shards(4), store, serial, lambda done, total: seen.append((done, total)))
    assert sorted(fn.calls) == [0, 1, 2, 3] and not run.failed and run.reused == 0
    assert {k: int(v["square"][0]) for k, v in run.results.items()} == {"s0": 0, "s1": 1, "s2": 4, "s3": 9}
    assert seen[0] == (0, 10) and seen[-1] == (10, 10)  # units: 1 + 2 + 3 + 4
    assert sorted(p.name for p in (tmp_path / "shards").iterdir()) == [f"s{i}.npz" for i in range(4)]

    again = Flaky()
    opened = []
    rerun = run_shards(again, shards(4), store, lambda n: opened.append(n) or serial(n))
    assert again.calls == [] and opened == [] and rerun.reused == 4  # no engine opened for no work
    assert {k: v["square"].tolist() for k, v in rerun.results.items()} == \
           {k: v["square"].tolist() for k, v in run.results.items()}


def test_a_shard_failing_once_is_retried_and_one_failing_twice_is_reported(tmp_path: Path) -> None:
    store = ShardStore(tmp_path)
    fn = Flaky({1: 1, 2: 2})
    run = run_shards(fn, shards(4), store, serial)
    assert fn.calls.count(1) == 2 and fn.calls.count(2) == 2
    assert set(run.results) == {"s0", "s1", "s3"}
    assert run.failed == {"s2": "ValueError: task 2 broke (second line)"}
    with pytest.raises(ShardsFailed) as err:
        require_all(run, "evaluation")
    message = str(err.value)
    assert "\n" not in message and "s2: ValueError: task 2 broke" in message and "3 finished" in message
    # the next run computes only the failed shard
    fixed = Flaky()
    rerun = run_shards(fixed, shards(4), store, serial)
    assert fixed.calls == [2] and not rerun.failed and rerun.reused == 3


def test_a_saved_shard_is_complete_or_absent(tmp_path: Path) -> None:
    store = ShardStore(tmp_path / "deep" / "shards")
    store.save("a", {"x": np.arange(5.0), "n": np.float64(2)})
    assert [p.name for p in (tmp_path / "deep" / "shards").iterdir()] == ["a.npz"]  # no temporary left
    back = store.load("a")
    assert back["x"].tolist() == [0, 1, 2, 3, 4] and float(back["n"]) == 2.0
    assert not store.has("b") and MemoryStore().has("a") is False
    assert safe_name("search:l2/../x y") == "search_l2_.._x_y"


def test_fingerprints_are_stable_across_processes_and_follow_the_content() -> None:
    module = torch.nn.Linear(3, 2)
    torch.nn.init.constant_(module.weight, 0.5)
    torch.nn.init.constant_(module.bias, 0.0)
    here = fingerprint("x", torch.arange(6.0), module, {"k": 1})
    code = ("import torch; from brushbot.cluster.fingerprint import fingerprint; m = torch.nn.Linear(3, 2); "
            "torch.nn.init.constant_(m.weight, 0.5); torch.nn.init.constant_(m.bias, 0.0); "
            "print(fingerprint('x', torch.arange(6.0), m, {'k': 1}))")
    there = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert here == there
    assert fingerprint("x", torch.arange(6.0) + 1, module, {"k": 1}) != here
    with torch.no_grad():
        module.bias[0] = 1.0
    assert fingerprint("x", torch.arange(6.0), module, {"k": 1}) != here


def test_the_cluster_address_comes_from_the_option_or_dasks_variable(monkeypatch) -> None:
    monkeypatch.delenv(ADDRESS_ENV, raising=False)
    assert ClusterConfig().address() is None
    monkeypatch.setenv(ADDRESS_ENV, "tcp://head:8786")
    assert ClusterConfig().address() == "tcp://head:8786"
    assert ClusterConfig(cluster="tcp://other:1").address() == "tcp://other:1"
    with pytest.raises(InputError, match="not both"):
        ClusterConfig(workers=2, cluster="tcp://head:8786")


def test_without_the_extra_commands_run_in_this_process_and_asking_for_workers_says_how(monkeypatch) -> None:
    monkeypatch.delenv(ADDRESS_ENV, raising=False)
    monkeypatch.setattr(engines, "engine_installed", lambda: False)
    with open_engine(ClusterConfig(), 10) as eng:
        assert isinstance(eng, SerialEngine)
    for cfg in (ClusterConfig(workers=2), ClusterConfig(cluster="tcp://head:8786")):
        with pytest.raises(InputError, match=r"pip install 'brushbot\[cluster\]'"), engine_for(cfg)(10):
            pass


def test_one_worker_or_one_pending_shard_runs_in_this_process(monkeypatch) -> None:
    monkeypatch.delenv(ADDRESS_ENV, raising=False)
    for cfg, pending in ((ClusterConfig(workers=1), 10), (ClusterConfig(workers=4), 1)):
        with open_engine(cfg, pending) as eng:
            assert isinstance(eng, SerialEngine)


def test_a_bad_cluster_option_is_one_line_and_exit_2(tmp_path: Path, capsys) -> None:
    from brushbot.cli.app import get_app
    from brushbot.cli.errors import run_guarded

    args = ["evaluate", "--images", str(tmp_path), "-o", str(tmp_path / "out"), "--workers", "2",
            "--cluster", "tcp://head:8786"]
    assert run_guarded(get_app(), args) == 2
    err = capsys.readouterr().err.strip()
    assert "not both" in err and "Traceback" not in err and len(err.splitlines()) == 1


def test_distill_states_collected_as_shards_are_those_collected_in_one_call(tmp_path: Path) -> None:
    """Two shards of two paintings, kept on disk and read back, equal ``collect`` painting the
    same four in batches of two (the seeds and painting numbers follow each batch's offset)."""
    from brushbot.core.brush import Brush
    from brushbot.learning.config import DistillConfig
    from brushbot.learning.distill_data import FIELDS, collect
    from brushbot.learning.distill_run import shortlist_actor
    from brushbot.learning.distill_shards import collect_shards
    from brushbot.planners.greedy.painter import GreedyPainter, greedy_spec

    torch.set_num_threads(1)
    spec = greedy_spec(Brush(), False)
    g = torch.Generator().manual_seed(0)
    targets = torch.nn.functional.interpolate(torch.rand(4, 3, 5, 5, generator=g), size=64, mode="bilinear")
    placement = shortlist_actor(DistillConfig(reward="l2")).placement
    painter = GreedyPainter(5, Brush())
    args = (painter, placement, targets, None, spec, "l2", 55)
    whole = collect(*args, first_painting=10, seed=3, per_batch=2)
    store = ShardStore(tmp_path)
    shards = collect_shards(*args, first_painting=10, seed=3, per_shard=2, store=store)
    assert len(list(tmp_path.glob("states-*.npz"))) == 2
    assert sorted(set(whole.painting.tolist())) == [10, 11, 12, 13]
    for name in FIELDS:
        assert torch.equal(getattr(whole, name), getattr(shards, name)), name
