"""A diverging run (NaN or inf losses) is a result: it reads back, scores 0, is never rerun."""

import sys
from pathlib import Path

import pytest

from benchmark.results import check_file, load_result
from benchmark.runner.plan import pending, plan
from benchmark.tables.render import render

sys.path.insert(0, str(Path(__file__).parent))


@pytest.mark.filterwarnings("ignore::benchmark.evaluate.InvalidActionWarning")
def test_a_diverged_run_reads_back_scores_zero_and_is_not_rerun(tmp_path):
    from benchmark.runner import execute

    runs = plan("smoke", ["toy"], ["diverging_method:make"], seeds=[0])
    execute(runs, results_root=tmp_path / "results", work_root=tmp_path / "work", threads=1)
    (path,) = (tmp_path / "results").rglob("seed0.json")
    result = load_result(path)
    assert check_file(path)[1] == []
    assert result.diverged_at == 20  # the second checkpoint's chunk held the first NaN
    assert result.checkpoints[0].train["actor/bc_mse"] is not None
    assert result.checkpoints[-1].train["critic/q_mean"] is None
    last = result.checkpoints[-1]
    assert not any(e.success for ev in last.evals for e in ev.episodes)
    assert pending(runs, tmp_path / "results") == []  # done: never rerun forever
    render("smoke", tmp_path / "results", tmp_path / "tables", curves=False)
    board = (tmp_path / "tables" / "smoke" / "leaderboard_toy.md").read_text()
    assert "DIVERGED (non-finite losses): seed 0 at step 20" in board
