"""`benchmark.make_env_and_dataset`: the README block runs; it is the protocol's env and view."""

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import benchmark
from benchmark import data, protocol

README = Path(__file__).parents[1] / "README.md"


def test_the_readme_block_runs(capsys):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    [block] = [b for b in blocks if "make_env_and_dataset" in b]
    scope: dict = {}
    exec(compile(block, str(README), "exec"), scope)
    env, loaded = scope["env"], scope["data"]
    assert env.observation_space.contains(scope["obs"])
    assert loaded.view == "labeled" and str(len(loaded)) in capsys.readouterr().out
    env.close()


def test_it_is_the_protocols_env_and_the_view_a_method_gets():
    p = protocol.get("toy", "smoke")
    env, got = benchmark.make_env_and_dataset("toy", "right", profile="smoke",
                                              view="labeled_task", progress=False)
    assert env.spec.id == p.env_id and env.spec.kwargs["task"] == "right"
    assert type(env).__name__ == "StabilityGuard"  # as evaluate.make_env builds it
    want = data.load(p.dataset_id, view=data.views.labeled("right"))
    assert got.view == "labeled:right"
    np.testing.assert_array_equal(got.rewards, want.rewards)
    np.testing.assert_array_equal(got.reward_mask, want.task_ids == p.tasks.index("right"))
    env.close()


@pytest.mark.parametrize("kwargs, error, says", [
    ({"suite": "nope"}, KeyError, "unknown suite 'nope'"),
    ({"suite": "toy", "task": "up"}, ValueError, "unknown task 'up' of suite 'toy'"),
    ({"suite": "toy", "view": "rewards"}, ValueError, "unknown view 'rewards'"),
])
def test_bad_arguments_say_which(kwargs, error, says):
    with pytest.raises(error, match=re.escape(says)):
        benchmark.make_env_and_dataset(**{"profile": "smoke", **kwargs})


def test_importing_benchmark_stays_light():
    code = ("import sys, benchmark; "
            "print(sorted(m for m in ('gymnasium', 'numpy', 'torch') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, check=True)
    assert out.stdout.strip() == "[]"
    assert callable(benchmark.make_env_and_dataset)
