"""A task-agnostic method (BC) in a per-task suite: one training per seed writes every file."""

import pytest

from benchmark.agent import DataRequest
from benchmark.results import check_file, load_result
from benchmark.runner import execute, pending, plan
from benchmark.runner.loop import run
from benchmark.runner.plan import share_training


def _evals(result):
    return [[(e.task, [ep.success for ep in e.episodes], [ep.length for ep in e.episodes])
             for e in c.evals] for c in result.checkpoints]


def test_share_training_merges_only_task_agnostic_per_task_runs():
    runs = plan("smoke", ["toy-tasks"], ["bc", "random"], seeds=[0, 1])
    assert len(runs) == 2 * 2 * 2
    merged = share_training(runs)
    assert [(r.method, r.task, r.seed, r.covers) for r in merged] == [
        ("bc", "left", 0, ("left", "right")),
        ("random", "left", 0, ()), ("random", "right", 0, ()),
        ("bc", "left", 1, ("left", "right")),
        ("random", "left", 1, ()), ("random", "right", 1, ()),
    ]
    multitask = plan("smoke", ["toy"], ["bc"])
    assert share_training(multitask) == multitask  # a multi-task run already serves every task


def test_one_training_writes_each_tasks_file_identical_to_separate_runs(tmp_path):
    runs = plan("smoke", ["toy-tasks"], ["bc"], seeds=[0])
    shared, separate = tmp_path / "shared", tmp_path / "separate"
    written = execute(runs, workers=1, results_root=shared, work_root=tmp_path / "w1",
                      show_progress=False, threads=1)
    assert len(written) == 1 and pending(runs, shared) == []  # one training, both files
    for spec in runs:
        path = spec.result_path(shared)
        assert check_file(path)[1] == []
        result = load_result(path)
        assert result.task == spec.task and result.trained_with == ["left", "right"]
        assert [e.task for c in result.checkpoints for e in c.evals] == [spec.task] * 4
        # The same agent as a run trained for this task alone (BC never reads the task).
        alone = load_result(run(spec, separate, tmp_path / "w2", threads=1))
        assert alone.trained_with is None
        assert _evals(result) == _evals(alone)
        assert [c.train for c in result.checkpoints] == [c.train for c in alone.checkpoints]


def test_a_task_agnostic_method_cannot_read_labels_or_examples():
    with pytest.raises(ValueError, match="task-agnostic"):
        DataRequest(view="labeled_task", task_agnostic=True)
    with pytest.raises(ValueError, match="task-agnostic"):
        DataRequest(success_examples=True, task_agnostic=True)
