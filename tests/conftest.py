import os

import pytest
import torch


def pytest_configure(config: pytest.Config) -> None:
    """Under pytest-xdist every worker shares the cores with the others: one torch thread each
    (and for the processes the tests start), or two workers on two cores run four threads."""
    if os.environ.get("PYTEST_XDIST_WORKER"):
        os.environ["OMP_NUM_THREADS"] = "1"
        torch.set_num_threads(1)


@pytest.fixture
def one_thread():
    """Small tensors gain nothing from threads, and oversubscribed cores (a training job beside
    the tests) made some tests 20× slower with two: run them on one, then restore."""
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(n)
