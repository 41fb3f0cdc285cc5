import pytest
import torch


@pytest.fixture
def one_thread():
    """Small tensors gain nothing from threads, and oversubscribed cores (a training job beside
    the tests) made some tests 20× slower with two: run them on one, then restore."""
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(n)
