"""`rewardless reproduce`: retrain into a folder of its own, render beside it, compare per cell."""

from pathlib import Path

import pytest
from typer.testing import CliRunner

from benchmark.runner import cli as runner_cli
from benchmark.tables import compare
from benchmark.tables.scores import Collection, Score


def _coll(rows: list[tuple[str, int, int, int]]) -> Collection:
    """A collection of toy scores: (method, seed, successes, episodes) on task 'left'."""
    coll = Collection("smoke", {})
    coll.scores = [Score("toy", m, "left", seed, 10, hits, n, True) for m, seed, hits, n in rows]
    return coll


def test_verdicts_identical_within_noise_and_differs():
    ours = _coll([("a", 0, 5, 10), ("a", 1, 5, 10), ("b", 0, 6, 10), ("c", 0, 0, 10),
                  ("d", 0, 3, 10)])
    ref = _coll([("a", 0, 5, 10), ("a", 1, 5, 10), ("b", 0, 4, 10), ("c", 0, 10, 10),
                 ("e", 0, 3, 10)])
    cells = {c.method: c for c in compare.compare(ours, ref)}
    assert cells["a"].verdict == "identical"
    assert cells["b"].verdict == "reproduced"  # 60% vs 40% on 10 episodes: noise
    assert cells["b"].tolerance == pytest.approx(1.96 * (2 * 0.5 * 0.5 / 10) ** 0.5)
    assert cells["c"].verdict == "differs"  # 0/10 vs 10/10 is not noise
    assert cells["d"].verdict == "no reference" and cells["e"].verdict == "not reproduced"
    text = compare.render(list(cells.values()), "smoke", Path("r"), Path("c"))
    assert "| toy | c | left | 0.0 (seeds 0) | 100.0 (seeds 0) | -100.0 |" in text


def test_reproduce_retrains_into_its_own_folder_and_compares(tmp_path, monkeypatch):
    monkeypatch.setattr(runner_cli, "paper_suites", lambda: ["toy"])
    monkeypatch.setattr(runner_cli, "table_methods", lambda suite: ["random", "bc"])
    monkeypatch.setenv("REWARDLESS_RUNS", str(tmp_path / "runs"))
    reference = tmp_path / "committed"
    app = runner_cli.app
    cli = CliRunner()
    made = cli.invoke(app, ["run", "--profile", "smoke", "--suite", "toy", "--methods",
                            "random,bc", "--results", str(reference)])
    assert made.exit_code == 0, made.output
    committed = sorted(p.read_bytes() for p in reference.rglob("seed*.json"))

    out = tmp_path / "repro" / "results"
    first = cli.invoke(app, ["reproduce", "--profile", "smoke", "--results", str(out),
                             "--reference", str(reference)])
    assert first.exit_code == 0, first.output
    assert "reusing" not in first.output
    table = (tmp_path / "repro" / "tables" / "smoke" / "comparison.md").read_text()
    assert "Summary: 4 identical." in table  # 2 methods x 2 tasks, same code, seeds, machine
    assert sorted(p.read_bytes() for p in reference.rglob("seed*.json")) == committed
    assert (tmp_path / "repro" / "tables" / "smoke" / "leaderboard_toy.md").exists()

    again = cli.invoke(app, ["reproduce", "--profile", "smoke", "--results", str(out),
                             "--reference", str(reference)])
    assert again.exit_code == 0 and "reusing 4 finished run(s)" in again.output
    assert "Reused finished runs (not retrained here): 4" in (
        tmp_path / "repro" / "tables" / "smoke" / "comparison.md").read_text()


def test_reproduce_refuses_to_write_into_the_reference(tmp_path, monkeypatch):
    monkeypatch.setattr(runner_cli, "paper_suites", lambda: ["toy"])
    got = CliRunner().invoke(runner_cli.app, ["reproduce", "--profile", "smoke", "--results",
                                              str(tmp_path), "--reference", str(tmp_path)])
    assert got.exit_code != 0
    assert "never writes into the results it is compared with" in str(got.exception)


def test_the_quick_slice_retrains_its_seeds_only_and_compares_like_for_like(
        tmp_path, monkeypatch):
    monkeypatch.setattr(compare, "QUICK", compare.Slice("smoke", "toy", ("random", "bc"), (1,),
                                                        "a toy slice"))
    monkeypatch.setenv("REWARDLESS_RUNS", str(tmp_path / "runs"))
    reference = tmp_path / "committed"
    cli = CliRunner()
    made = cli.invoke(runner_cli.app, ["run", "--profile", "smoke", "--suite", "toy",
                                       "--methods", "random,bc", "--results", str(reference)])
    assert made.exit_code == 0, made.output
    out = tmp_path / "repro" / "results"
    got = cli.invoke(runner_cli.app, ["reproduce", "--quick", "--results", str(out),
                                      "--reference", str(reference), "--workers", "2"])
    assert got.exit_code == 0, got.output
    assert sorted(p.relative_to(out).as_posix() for p in out.rglob("seed*.json")) == [
        "smoke/toy/bc/seed1.json", "smoke/toy/random/seed1.json"]
    text = (tmp_path / "repro" / "tables" / "smoke" / "comparison.md").read_text()
    assert "**4 of 4 cells reproduced** within evaluation noise (4 identical)" in text
    assert "(seeds 1) | " in text and "(seeds 0" not in text  # seed 1 against seed 1 alone
    assert "PROFILE=cpu" in text and "4 of 4 cells reproduced" in got.output


def test_the_eta_falls_from_the_estimates_while_runs_go():
    from benchmark.runner.backends import _Tracker

    clock = [100.0]
    tracker = _Tracker(3, 2, False, {"a": 60.0, "b": 60.0, "c": 30.0}, ["a", "b", "c"])
    monkey = pytest.MonkeyPatch()
    monkey.setattr("benchmark.runner.backends.time.perf_counter", lambda: clock[0])
    try:
        assert tracker.eta_seconds() == 75.0  # (60 + 60 + 30) / 2 workers
        tracker.start("a")
        tracker.start("b")
        clock[0] += 40
        assert tracker.eta_seconds() == 35.0  # (20 + 20 + 30) / 2
        tracker.finish("a", lambda: None, [], [])
        tracker.start("c")
        clock[0] += 10
        assert tracker.eta_seconds() == 15.0  # (10 + 20) / 2
    finally:
        monkey.undo()
