"""A throwaway datasets root and a fake roller, so the data layer is tested without MuJoCo."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

from benchmark.data import generation as gen
from benchmark.data import spec as spec_mod
from benchmark.data.episode import Behaviour, Episode
from benchmark.envs.doordrawer import TASKS as DOORDRAWER_TASKS

FAKE_SPEC = """
id = "fake/tiny-v1"
domain = "doordrawer"
images = {images}
seed = 7
episodes_per_shard = 2
[[groups]]
task = "door-open"
episodes = 3
[[groups.behaviours]]
policy = "expert"
noise = 0.1
[[groups]]
task = "drawer-close"
episodes = 2
[[groups.behaviours]]
policy = "random"
"""

SUCCESS_SPEC = """
id = "fake/success-v1"
kind = "success_examples"
domain = "doordrawer"
images = true
seed = 8
episodes_per_shard = 2
[[groups]]
task = "door-open"
examples = 3
[[groups.behaviours]]
policy = "expert"
"""


class FakeRoller:
    """Deterministic random episodes: 5..8 steps, success from a seeded coin."""

    def __init__(self, images: bool) -> None:
        self.images = images

    def rollout(self, task: str, behaviour: Behaviour, seed: int) -> Episode:
        rng = np.random.default_rng(seed)
        t = int(rng.integers(5, 9))
        k = len(DOORDRAWER_TASKS)
        successes = rng.random((t, k)) < 0.3
        return Episode(
            task_id=DOORDRAWER_TASKS.index(task),
            reset_seed=seed,
            policy=behaviour.name,
            observations=rng.normal(size=(t + 1, 6)).astype(np.float32),
            actions=rng.uniform(-1, 1, (t, 4)).astype(np.float32),
            terminated=np.zeros(t, bool),
            truncated=np.arange(t) == t - 1,
            rewards=successes.astype(np.float32),
            successes=successes,
            images=rng.integers(0, 255, (t + 1, 8, 8, 3), dtype=np.uint8) if self.images else None,
        )


@pytest.fixture
def fake_datasets(tmp_path, monkeypatch):
    """A datasets/ root holding fake/tiny-v1 (state) and fake/success-v1, and a cache dir."""
    root = tmp_path / "datasets"
    for did, text in (
        ("fake/tiny-v1", FAKE_SPEC.format(images="false")),
        ("fake/img-v1", FAKE_SPEC.format(images="true").replace("fake/tiny-v1", "fake/img-v1")),
        ("fake/success-v1", SUCCESS_SPEC),
    ):
        (root / did).mkdir(parents=True)
        (root / did / "spec.toml").write_text(textwrap.dedent(text))
    monkeypatch.setattr(spec_mod, "datasets_root", lambda: root)
    spec_mod.get_spec.cache_clear()
    monkeypatch.setattr(gen, "_roller", lambda domain, images: FakeRoller(images))
    cache = tmp_path / "cache"
    monkeypatch.setenv("REWARDLESS_DATA", str(cache))
    yield root, cache
    spec_mod.get_spec.cache_clear()
