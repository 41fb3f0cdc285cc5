"""A real Dask cluster on this machine: a scheduler and two worker processes started as a user
would start them, ``evaluate`` and ``distill`` run on it, a worker killed mid-run, and the
results compared with a run in one process. Also the Dask engine's retry and failure report."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import torch
from PIL import Image, ImageOps

pytest.importorskip("distributed")

from brushbot.cluster.config import ClusterConfig  # noqa: E402
from brushbot.cluster.engine import DaskEngine, engine_for  # noqa: E402
from brushbot.cluster.run import Shard, ShardsFailed, require_all, run_shards  # noqa: E402
from brushbot.cluster.store import MemoryStore  # noqa: E402

ROOT = Path(__file__).parents[1]
EXAMPLES = ROOT / "examples"


@pytest.fixture(autouse=True)
def _one_thread():
    """The run in this process on one thread, as each worker runs its shards."""
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(n)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def real_cluster(logs: Path, workers: int = 2) -> Iterator[tuple[str, list[subprocess.Popen]]]:
    """A scheduler and ``workers`` single-threaded workers (no nanny: a killed one stays dead),
    each its own process; yields the scheduler's address and the worker processes."""
    from distributed import Client

    logs.mkdir(parents=True, exist_ok=True)
    address = f"tcp://127.0.0.1:{free_port()}"
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
           "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")])}
    procs = []

    def start(module: str, *args: str, name: str) -> subprocess.Popen:
        out = open(logs / f"{name}.log", "wb")  # noqa: SIM115 - closed with the process below
        proc = subprocess.Popen([sys.executable, "-m", f"distributed.cli.{module}", *args], env=env,
                                stdout=out, stderr=subprocess.STDOUT)
        procs.append((proc, out))
        return proc

    try:
        start("dask_scheduler", "--host", "127.0.0.1", "--port", address.rsplit(":", 1)[1], "--no-dashboard",
              name="scheduler")
        ws = [start("dask_worker", address, "--nthreads", "1", "--no-nanny", "--no-dashboard", "--name", f"w{i}",
                    "--death-timeout", "60", name=f"w{i}") for i in range(workers)]
        with Client(address, timeout="60s") as client:
            client.wait_for_workers(workers, timeout=120)
        yield address, ws
    finally:
        for proc, out in reversed(procs):
            if proc.poll() is None:
                proc.terminate()
                try:
                    proc.wait(20)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()
            out.close()


class KillAfterFirstShard(threading.Thread):
    """Kills ``worker`` (SIGKILL, mid-shard) as soon as ``pattern`` first appears in ``folder``,
    noting how many shards were finished then."""

    def __init__(self, worker: subprocess.Popen, folder: Path, pattern: str) -> None:
        super().__init__(daemon=True)
        self.worker, self.folder, self.pattern = worker, folder, pattern
        self.finished_at_kill: int | None = None
        self.stop = threading.Event()

    def run(self) -> None:
        while not self.stop.is_set():
            done = list(self.folder.glob(self.pattern)) if self.folder.is_dir() else []
            if done:
                os.kill(self.worker.pid, signal.SIGKILL)
                self.finished_at_kill = len(done)
                return
            time.sleep(0.05)


def images(folder: Path, n: int = 6) -> Path:
    """``n`` distinct photos from the two examples (flipped, mirrored, rotated)."""
    folder.mkdir()
    looks = [lambda im: im, ImageOps.mirror, ImageOps.flip, lambda im: im.rotate(90)]
    for i in range(n):
        src = Image.open(EXAMPLES / ("astronaut.png", "grace_hopper.jpg")[i % 2]).convert("RGB")
        looks[(i // 2) % len(looks)](src).resize((96, 96)).save(folder / f"{i:02d}.png")
    return folder


@pytest.mark.slow
def test_evaluate_on_a_cluster_that_loses_a_worker_equals_the_serial_run(tmp_path: Path) -> None:
    from brushbot.cli.app import get_app
    from brushbot.cli.errors import run_guarded

    faces = images(tmp_path / "faces")
    args = ["evaluate", "--images", str(faces), "--policies", "greedy:l2,greedy:cm-l1", "--strokes", "30",
            "--batch", "1", "--grid-samples", "2"]
    assert run_guarded(get_app(), [*args, "-o", str(tmp_path / "serial"), "--workers", "1"]) == 0
    with real_cluster(tmp_path / "logs") as (address, workers):
        killer = KillAfterFirstShard(workers[0], tmp_path / "cluster" / "shards", "greedy_*.npz")
        killer.start()
        assert run_guarded(get_app(), [*args, "-o", str(tmp_path / "cluster"), "--cluster", address]) == 0
        killer.stop.set()
        assert workers[0].poll() is not None and workers[1].poll() is None
    assert killer.finished_at_kill is not None and killer.finished_at_kill < 12, "the kill came after the run"
    serial, cluster = tmp_path / "serial", tmp_path / "cluster"
    assert (cluster / "evaluation.csv").read_bytes() == (serial / "evaluation.csv").read_bytes()
    for grid in (serial / "grids").iterdir():
        assert np.array_equal(np.asarray(Image.open(grid)), np.asarray(Image.open(cluster / "grids" / grid.name)))
    assert len(list((cluster / "shards").glob("*.npz"))) == 6 + 12  # targets + planner × image


@pytest.mark.slow
def test_distill_on_a_cluster_that_loses_a_worker_equals_the_serial_run(tmp_path: Path) -> None:
    from brushbot.agent.policy_file import load_policy
    from brushbot.learning.config import DistillConfig
    from brushbot.learning.distill_run import run_distill

    faces = images(tmp_path / "faces", 4)
    cfg = DistillConfig(reward="l2", strokes=55, paintings=4, rounds=1, epochs=1, batch=4, hold_every=2)
    serial = run_distill(cfg, faces, tmp_path / "serial", per_shard=1)
    with real_cluster(tmp_path / "logs") as (address, workers):
        killer = KillAfterFirstShard(workers[1], tmp_path / "cluster" / "shards", "states-*.npz")
        killer.start()
        cluster = run_distill(cfg, faces, tmp_path / "cluster", per_shard=1,
                              engine=engine_for(ClusterConfig(cluster=address)))
        killer.stop.set()
        assert workers[1].poll() is not None and workers[0].poll() is None
    assert killer.finished_at_kill is not None and killer.finished_at_kill < 4, "the kill came after the run"
    a = torch.load(tmp_path / "serial" / "states-1.pt", weights_only=True)
    b = torch.load(tmp_path / "cluster" / "states-1.pt", weights_only=True)
    assert a.keys() == b.keys() and len(a["classes"]) > 0
    for name in a:
        assert torch.equal(a[name], b[name]), name
    ra, rb = (load_policy(p).actor.placement.ranker.state_dict() for p in (serial, cluster))
    for name in ra:
        assert torch.equal(ra[name], rb[name]), name


CALLS: list[int] = []


def raise_on_two(task: int) -> dict[str, np.ndarray]:
    CALLS.append(task)
    if task == 2:
        raise RuntimeError("two is\nbroken")
    return {"v": np.array([task])}


def test_the_dask_engine_retries_a_shard_that_raised_and_reports_it_after_the_second_try() -> None:
    from distributed import Client, LocalCluster

    CALLS.clear()
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as lc, \
            Client(lc) as client:
        engine = DaskEngine(client, "in-process")
        run = run_shards(raise_on_two, [Shard(f"k{i}", i) for i in range(4)], MemoryStore(),
                         lambda _pending: contextlib.nullcontext(engine))
    assert sorted(CALLS) == [0, 1, 2, 2, 3]
    assert set(run.results) == {"k0", "k1", "k3"} and run.failed == {"k2": "RuntimeError: two is broken"}
    with pytest.raises(ShardsFailed, match="k2: RuntimeError: two is broken"):
        require_all(run, "test")
