"""The regression check's pieces: band rule, comparison, band file, the committed bands.

The check itself (retraining every baseline) runs in ``make regression``; that it catches
injected bugs is ``tests/test_regression_mutations.py``.
"""

import json

import pytest

from benchmark import protocol, regression
from benchmark.agent import config_hash, load_method, run_config
from benchmark.cli import main
from benchmark.regression import BandFile, BandFileError, MethodBands


def _file(methods: dict[str, MethodBands], protocol_hash: str = "p" * 16) -> BandFile:
    return BandFile(
        schema_version=1, note=regression.NOTE, suite="toy", profile="ci",
        protocol_hash=protocol_hash, command="rewardless regression update --seeds 0-1",
        code_version="abc", made_at="2026-01-01T00:00:00+00:00", packages={"torch": "x"},
        hardware={"cpu": "test", "cores": 2}, torch_threads=1, wall_time_s=1.0,
        rule=dict(regression.RULE), methods=methods)


def _method(runs: dict[int, dict[str, float]], config: str = "c" * 16) -> MethodBands:
    return regression.method_bands("pkg.mod:make", config, runs, "abc", "now")


RUNS = {0: {"success/left": 1.0, "critic/q_mean": 7.2}, 1: {"success/left": 0.9,
                                                            "critic/q_mean": 7.3}}


def test_band_holds_every_seed_and_is_wider_than_the_seeds():
    lo, hi = regression.band("critic/q_mean", [7.2, 7.3, 7.25])
    assert lo < 7.2 and hi > 7.3
    assert hi - lo >= 2 * regression.RULE["relative_pad"] * 7.25  # a quarter of the median a side
    lo, hi = regression.band("sharing/weight", [0.0, 0.0])  # no spread: still a band
    assert lo < 0.0 < hi


def test_success_band_stays_within_zero_and_one():
    assert regression.band("success/left", [1.0, 1.0]) == (0.8, 1.0)
    assert regression.band("success/left", [0.0, 0.1]) == (0.0, pytest.approx(0.3))
    lo, hi = regression.band("success/left", [0.5, 0.9])  # spread 0.4 widens by 0.4 a side
    assert (lo, hi) == (pytest.approx(0.1), 1.0)


def test_band_from_a_broken_run_is_refused():
    with pytest.raises(ValueError, match="non-finite at seed"):
        _method({0: {"critic/q_mean": 1.0}, 1: {"critic/q_mean": None}})
    with pytest.raises(ValueError, match="missing or non-finite at seed.*1"):
        _method({0: {"critic/q_mean": 1.0}, 1: {}})


def test_compare_passes_in_band_and_names_each_failure():
    bands = _file({"m": _method(RUNS)})
    ok, checked = regression.compare(bands, {"m": RUNS}, {"m": "c" * 16}, "p" * 16, ["m"])
    assert ok == [] and checked == 4
    bad = {0: {"success/left": 0.05, "critic/q_mean": -0.6}, 1: {"success/left": 1.0}}
    failures, _ = regression.compare(bands, {"m": bad}, {"m": "c" * 16}, "p" * 16, ["m"])
    by_key = {(f.seed, f.metric): f for f in failures}
    assert set(by_key) == {(0, "success/left"), (0, "critic/q_mean"), (1, "critic/q_mean")}
    assert by_key[0, "critic/q_mean"].got == "-0.6"
    assert by_key[1, "critic/q_mean"].got.startswith("nothing")
    line = str(by_key[0, "success/left"])
    assert "m" in line and "success/left" in line and "[0.7, 1]" in line and "0.05" in line


def test_compare_rejects_stale_bands_and_missing_ones():
    bands = _file({"m": _method(RUNS)})
    runs = {0: {**RUNS[0], "actor/entropy": 0.1}}
    failures, _ = regression.compare(bands, {"m": runs}, {"m": "d" * 16}, "q" * 16, ["m", "new"])
    what = {(f.method, f.metric) for f in failures}
    assert ("*", "protocol") in what  # the ci protocol changed since the bands were made
    assert ("m", "config") in what  # the method's ci config changed
    assert ("new", None) in what  # a registered method without bands
    assert ("m", "actor/entropy") in what  # a statistic without a band


def test_band_file_round_trip_is_atomic(tmp_path):
    path = tmp_path / "sub" / "bands.json"
    bands = _file({"m": _method(RUNS)})
    regression.write_bands(path, bands)
    assert regression.read_bands(path) == bands
    assert [p.name for p in path.parent.iterdir()] == ["bands.json"]  # no temp file left


@pytest.mark.parametrize("content, message", [
    (None, "no band file"),
    ("{not json", "cannot be read as JSON"),
    (json.dumps({"schema_version": 9}), "schema_version 9"),
])
def test_unusable_band_files_are_named(tmp_path, content, message):
    path = tmp_path / "bands.json"
    if content is not None:
        path.write_text(content)
    with pytest.raises(BandFileError, match=message) as err:
        regression.read_bands(path)
    assert str(path) in str(err.value)


def test_unknown_key_in_band_file_is_named(tmp_path):
    path = tmp_path / "bands.json"
    raw = _file({"m": _method(RUNS)}).model_dump(mode="json")
    raw["methods"]["m"]["metrics"]["success/left"]["low"] = 0.5
    path.write_text(json.dumps(raw))
    with pytest.raises(BandFileError, match=r"methods\.m\.metrics\.success/left\.low"):
        regression.read_bands(path)


def test_cli_names_a_missing_band_file(tmp_path, capsys):
    missing = tmp_path / "none.json"
    assert main(["regression", "check", "--bands", str(missing)]) == 2
    assert str(missing) in capsys.readouterr().err.replace("\n", "")


def test_diff_names_what_moved():
    old = _file({"m": _method(RUNS), "gone": _method(RUNS)})
    moved = {0: {"success/left": 0.5, "critic/q_mean": 7.2}, 1: RUNS[1]}
    new = _file({"m": _method(moved), "added": _method(RUNS)})
    lines = regression.diff_bands(old, new)
    assert "added: added" in lines and "gone: removed" in lines
    assert any(line.startswith("m success/left: [0.7, 1] -> [") for line in lines)
    assert not any("critic/q_mean" in line for line in lines)
    assert regression.diff_bands(new, new) == []


def test_parse_seeds():
    assert regression.parse_seeds("0-4") == [0, 1, 2, 3, 4]
    assert regression.parse_seeds("3,0-1") == [0, 1, 3]
    with pytest.raises(ValueError, match="'a'"):
        regression.parse_seeds("0,a")


# ------------------------------------------------------------------------- the committed bands


@pytest.fixture(scope="module")
def committed() -> BandFile:
    return regression.read_bands(regression.default_bands_file())


def test_committed_bands_cover_every_reference_baseline_at_the_current_setup(committed):
    assert sorted(committed.methods) == sorted(regression.reference_methods())
    assert committed.protocol_hash == protocol.get("toy", "ci").hash
    for name, mb in committed.methods.items():
        assert mb.config_hash == config_hash(run_config(load_method(name), "toy", "ci")), name
        assert len(mb.seeds) >= 3 and set(mb.seeds) >= set(regression.CHECK_SEEDS)


def test_committed_bands_follow_from_their_recorded_values(committed):
    """Every band is the rule applied to its seeds' values: a hand-edited band fails here."""
    for name, mb in committed.methods.items():
        for metric, b in mb.metrics.items():
            assert sorted(b.values) == mb.seeds, (name, metric)
            assert (b.lo, b.hi) == regression.band(metric, list(b.values.values())), (name, metric)
    assert committed.command.startswith("rewardless regression update --seeds")
    assert committed.rule == regression.RULE


#: Baselines whose success band does not clear the random agent's on every task at toy/ci (the
#: bands of seeds 0-4 in bands.json): the example-based RCE (0.0-0.2 on the right task) does not
#: learn at this budget (CEBORL does since its 10-step target, beta 0.1 and mu with pi(s));
#: VICE (left 0.05-1.0), RCE (right 0.5-1.0) and ORIL (left 0.2-1.0) learn at some seeds only,
#: so a task's band reaches 0. Their statistics' bands still catch the mutations (VICE's and
#: RCE's are in the mutation test); making their ci configs learn reliably is open.
NOT_YET_LEARNING = {"rce-examples", "vice", "rce", "oril"}


def test_committed_bands_separate_working_learners_from_random(committed):
    """The signal: every learning baseline clears the random agent's band on every task."""
    tasks = protocol.get("toy", "ci").tasks
    floor = max(committed.methods["random"].metrics[f"success/{t}"].hi for t in tasks)
    for name, mb in committed.methods.items():
        clears = all(mb.metrics[f"success/{t}"].lo > floor for t in tasks)
        if name in NOT_YET_LEARNING:
            assert not clears, f"{name} learns at toy/ci now: drop it from NOT_YET_LEARNING"
        elif name != "random":
            assert clears, name


def test_check_runs_the_random_agent_in_its_band(committed, tmp_path):
    """The check end to end on its cheapest method (a few seconds): run, read, compare."""
    report = regression.check(regression.default_bands_file(), ["random"], [0], workers=1,
                              results=tmp_path, show_progress=False)
    assert report.passed, [str(f) for f in report.failures]
    assert report.checked == len(committed.methods["random"].metrics)
    assert (tmp_path / "ci" / "toy" / "random" / "seed0.json").exists()
