"""Shared fixtures of the runner tests."""

import pytest


@pytest.fixture
def timeless():
    """A result as a dict without its wall-clock fields: what must match between two runs."""

    def strip(result):
        d = result.model_dump()
        for key in ("wall_time_s", "started_at", "finished_at"):
            d.pop(key)
        for c in d["checkpoints"]:
            c.pop("wall_time_s")
        return d

    return strip
