"""Runs cannot touch each other (issue 47): each runs in a process of its own, a dead one is named.

Faults injected: a method that patches the reference BC when it is built, one whose process
exits mid-run, one whose process is SIGKILLed. Each test is bounded by pytest's timeout and by
the smoke runs' few seconds.
"""

import sys
from pathlib import Path

import pytest

from benchmark.results import load_result
from benchmark.runner import execute, plan
from benchmark.runner.backends import RunFailures

sys.path.insert(0, str(Path(__file__).parent))


def _evals(path):
    return [c.evals for c in load_result(path).checkpoints]


@pytest.mark.parametrize("workers", [1, 2])
def test_a_method_that_patches_the_library_cannot_change_a_later_run(tmp_path, workers):
    (alone,) = plan("smoke", ["toy"], ["bc"], seeds=[0])
    execute([alone], results_root=tmp_path / "alone", work_root=tmp_path / "w0",
            show_progress=False, threads=1)
    runs = plan("smoke", ["toy"], ["hostile_methods:meddler", "bc"], seeds=[0])
    execute(runs, workers=workers, results_root=tmp_path / "both", work_root=tmp_path / "w1",
            show_progress=False, threads=1)
    meddled, bc_after = (r.result_path(tmp_path / "both") for r in runs)
    assert _evals(bc_after) == _evals(alone.result_path(tmp_path / "alone"))
    assert _evals(meddled) != _evals(bc_after)  # the patch did act, in its own process


@pytest.mark.parametrize(("name", "how"), [
    ("vanishing", "its process exited with code 3 without a result"),
    ("killed", "its process was killed by SIGKILL"),
])
@pytest.mark.parametrize("workers", [1, 2])
def test_a_run_whose_process_dies_is_named_and_the_others_go_on(tmp_path, name, how, workers):
    runs = plan("smoke", ["toy"], [f"hostile_methods:{name}", "random", "bc"], seeds=[0])
    with pytest.raises(RunFailures) as err:
        execute(runs, workers=workers, results_root=tmp_path, work_root=tmp_path / "w",
                show_progress=False, threads=1)
    assert err.value.failures == [(f"smoke/toy/{name}/seed0", how)]
    assert not runs[0].result_path(tmp_path).exists()
    for later in runs[1:]:
        assert load_result(later.result_path(tmp_path)).checkpoints
