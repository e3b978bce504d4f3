"""Shared fixtures of the baseline tests."""

import pytest
import torch


@pytest.fixture(autouse=True)
def _one_thread():
    """Train on one torch thread, then restore the setting.

    A 2-core machine shared by many processes: 2 torch threads are many times slower than 1.
    """
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)
