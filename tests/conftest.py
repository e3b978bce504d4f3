"""Session-wide fixtures: the toy dataset every runner test reads, made present once."""

import pytest


@pytest.fixture(scope="session", autouse=True)
def toy_dataset():
    """``toy/reach-v1`` in the cache ($REWARDLESS_DATA): downloaded or regenerated (~1 s)."""
    from benchmark.data import get

    get("toy/reach-v1")
