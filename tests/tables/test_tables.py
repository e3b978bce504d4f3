import json
import re
import shutil

import pytest
from typer.testing import CliRunner

from benchmark.agent import methods
from benchmark.runner import execute, plan
from benchmark.runner.cli import app
from benchmark.tables import TABLES, paper_values, render
from benchmark.tables.render import NOT_IMPLEMENTED, NOT_RUN, STALE


def test_every_paper_cell_has_a_published_value():
    values = paper_values()
    for spec in TABLES:
        for method, _ in spec.methods:
            for col in spec.columns:
                assert col.key in values[spec.id][method], (spec.id, method, col.key)


def test_paper_values_spot_checks():
    v = paper_values()
    assert v["eb_table1"]["ceborl"]["all"] == 0.63
    assert v["eb_table1"]["bc"]["dial-turn"] == 0.11
    assert v["ds_table1"]["cuds"]["average"] == [71.2, 11.3]
    assert v["ds_table1"]["vice"]["door-close"] == [66.7, 47.1]
    assert v["ds_table2"]["sharing-all"]["place-divider-plate"] == [79.2, 6.3]
    assert v["ds_table3"]["cds"]["antmaze-large"] == [22.8, 4.5]
    assert v["ds_table4"]["acl"]["drawer-close"] == [100.0, 0.0]


@pytest.fixture(scope="module")
def toy_results(tmp_path_factory):
    root = tmp_path_factory.mktemp("toy")
    execute(plan("smoke", ["toy"], ["bc", "random"]), results_root=root / "results",
            work_root=root / "work", show_progress=False, threads=1)
    return root / "results"


def test_cells_that_cannot_be_filled_say_why(toy_results, tmp_path):
    render("smoke", toy_results, tmp_path, curves=False)
    eb = (tmp_path / "smoke" / "eb_table1.md").read_text()
    assert f"{NOT_RUN} (11.0)" in eb  # BC is implemented but has no multimodal smoke results
    if "ceborl" not in methods():
        assert f"{NOT_IMPLEMENTED} (63.0)" in eb
    ds1 = (tmp_path / "smoke" / "ds_table1.md").read_text()
    assert f"{NOT_RUN} (31.5 ± 3.0)" in ds1  # antmaze-medium: a suite now, without smoke results
    assert "dataset not public (75.0 ± 3.3)" in (tmp_path / "smoke" / "ds_table2.md").read_text()
    tex = (tmp_path / "smoke" / "ds_table1.tex").read_text()
    assert r"\begin{tabular}" in tex and r"$\pm$" in tex
    board = (tmp_path / "smoke" / "leaderboard_toy.md").read_text()
    # every episode of both seeds succeeded: 100%, and an interval that few episodes leave wide
    assert re.search(r"\| bc \| 100\.0 \[\d\d\.\d, 100\.0\] \|", board), board
    assert "IQM" in (tmp_path / "smoke" / "aggregates.md").read_text()


def test_the_index_links_the_filmstrips_beside_the_tables(toy_results, tmp_path):
    render("smoke", toy_results, tmp_path, curves=False)
    assert "Filmstrips" not in (tmp_path / "smoke" / "index.md").read_text()
    (tmp_path / "smoke" / "filmstrip_toy_bc_seed0.png").write_bytes(b"png")
    render("smoke", toy_results, tmp_path, curves=False)
    index = (tmp_path / "smoke" / "index.md").read_text()
    assert "- [filmstrip_toy_bc_seed0](filmstrip_toy_bc_seed0.png)" in index
    assert (tmp_path / "smoke" / "filmstrip_toy_bc_seed0.png").exists()  # kept, not re-rendered


def test_malformed_result_rejected_by_name(toy_results, tmp_path):
    results = tmp_path / "results"
    shutil.copytree(toy_results, results)
    bad = results / "smoke" / "toy" / "bc" / "seed1.json"
    raw = json.loads(bad.read_text())
    del raw["checkpoints"][0]["evals"]
    bad.write_text(json.dumps(raw))
    written = render("smoke", results, tmp_path / "tables", curves=False)
    rejected = tmp_path / "tables" / "smoke" / "rejected.md"
    assert rejected in written and "seed1.json" in rejected.read_text()
    board = (tmp_path / "tables" / "smoke" / "leaderboard_toy.md").read_text()
    assert "| bc |" in board and "| random |" in board  # the rest still renders
    assert "[1/2 seeds]" in board  # bc's bad seed is not scored
    assert "| bc | 100.0 (no interval) [1/2 seeds] |" in board  # one seed left: no interval


def test_tables_never_mix_profiles(toy_results, tmp_path):
    results = tmp_path / "results"
    shutil.copytree(toy_results / "smoke", results / "cpu")
    render("cpu", results, tmp_path / "tables", curves=False)
    assert "filed under 'cpu'" in (tmp_path / "tables" / "cpu" / "rejected.md").read_text()
    assert "leaderboard_toy.md" not in {p.name for p in (tmp_path / "tables" / "cpu").iterdir()}


def test_results_of_an_older_protocol_are_not_scored(toy_results, tmp_path):
    results = tmp_path / "results"
    shutil.copytree(toy_results, results)
    from benchmark.protocol import protocol_hash

    for path in (results / "smoke" / "toy" / "random").glob("*.json"):
        raw = json.loads(path.read_text())
        raw["protocol"]["source"] = "an older protocol"
        raw["protocol_hash"] = protocol_hash(raw["protocol"])
        path.write_text(json.dumps(raw))
    render("smoke", results, tmp_path / "t", curves=False)
    board = (tmp_path / "t" / "smoke" / "leaderboard_toy.md").read_text()
    assert "| random |" not in board and "| bc |" in board
    from benchmark.tables.scores import collect

    assert ("toy", "random") in collect(results, "smoke").stale


def test_a_task_whose_only_results_are_stale_says_stale_not_not_run():
    from benchmark.tables.render import column_samples
    from benchmark.tables.scores import Collection, Score
    from benchmark.tables.specs import Column

    coll = Collection("cpu", {("multimodal", "oril"): []})
    coll.scores = [Score("multimodal", "oril", "dial-turn", 0, 10, 1, 10, True)]
    coll.stale_tasks = {("multimodal", "oril", "plate-slide")}

    def cell(task: str | None):
        return column_samples(coll, Column(task or "all", "", "multimodal", task), "oril")

    assert cell("plate-slide") == STALE  # its rerun has not landed yet
    assert cell("door-open") == NOT_RUN  # never run
    assert cell(None) == STALE  # the average lacks a stale task
    assert cell("dial-turn")[0].rates.tolist() == [[0.1]]
    coll.stale_tasks = set()
    assert cell(None) == NOT_RUN


@pytest.mark.slow
def test_bc_smoke_end_to_end_on_doordrawer(tmp_path, monkeypatch):
    """The real door/drawer env and dataset: generate, train BC, evaluate, render."""
    from benchmark import data

    monkeypatch.setenv("REWARDLESS_DATA", str(tmp_path / "data"))
    data.get("doordrawer/multitask-tiny-v1", log=lambda _: None)
    results, tables = tmp_path / "results", tmp_path / "tables"
    cli = CliRunner()
    out = cli.invoke(app, ["run", "--profile", "smoke", "--suite", "doordrawer", "--methods",
                           "bc", "--threads", "1", "--results", str(results)])
    assert out.exit_code == 0, out.output
    assert sorted(p.name for p in (results / "smoke" / "doordrawer" / "bc").iterdir()) == [
        "seed0.json", "seed1.json"]
    out = cli.invoke(app, ["tables", "--profile", "smoke", "--results", str(results),
                           "--out", str(tables)])
    assert out.exit_code == 0, out.output
    board = (tables / "smoke" / "leaderboard_doordrawer.md").read_text()
    assert "| bc | " in board and "door-open" in board
    assert (tables / "smoke" / "curves_doordrawer.png").stat().st_size > 1000
    rerun = cli.invoke(app, ["run", "--profile", "smoke", "--suite", "doordrawer", "--methods",
                             "bc", "--results", str(results)])
    assert "2 done, 0 to run" in rerun.output


def test_example_based_table_names_registered_methods():
    from benchmark.tables.specs import TABLES as SPECS

    (eb,) = [s for s in SPECS if s.id == "eb_table1"]
    assert {m for m, _ in eb.methods} <= set(methods())


@pytest.mark.slow
def test_example_based_smoke_result_fills_its_cell(tmp_path):
    """One CEBORL smoke run (one task, one seed) through the runner renders in Table 1."""
    execute(plan("smoke", ["multimodal"], ["ceborl"], seeds=[0], tasks=["door-open"]),
            results_root=tmp_path / "results", work_root=tmp_path / "work",
            show_progress=False, threads=1)
    render("smoke", tmp_path / "results", tmp_path / "tables", curves=False)
    eb = (tmp_path / "tables" / "smoke" / "eb_table1.md").read_text()
    (row,) = [line for line in eb.splitlines() if line.startswith("| CEBORL |")]
    assert "[1/2 seeds]" in row and NOT_IMPLEMENTED not in row


def test_results_on_other_data_are_shown_apart_never_averaged(toy_results, tmp_path):
    from benchmark.tables.scores import collect

    root = tmp_path / "results"
    shutil.copytree(toy_results, root)
    path = root / "smoke" / "toy" / "bc" / "seed1.json"
    raw = json.loads(path.read_text())
    real = raw["datasets"][0]["sha256"]
    raw["datasets"][0]["sha256"] = "f" * 64  # made from other bytes of the same dataset id
    path.write_text(json.dumps(raw))
    coll = collect(root, "smoke")
    (other,) = coll.apart[("toy", "bc")]
    kept, apart = coll.counts("toy", "bc")[1], coll.counts("toy", other)[1]
    assert len(kept) == len(apart) == 1 and {*kept, *apart} == {0, 1}  # one seed each
    # the name says what the set-apart seed rests on: the other bytes, or the real ones
    assert ("ffffffffffff" in other) == (apart == (1,)) and (real[:12] in other) == (apart == (0,))
    render("smoke", root, tmp_path / "tables", curves=False)
    board = (tmp_path / "tables" / "smoke" / "leaderboard_toy.md").read_text()
    assert f"| {other} |" in board and "set apart as" in board
