import pytest

from benchmark.runner import pending, plan
from benchmark.runner.loop import run


def test_per_task_suite_expands_method_task_seed():
    runs = plan("smoke", ["multimodal"], ["bc", "random"])
    assert len(runs) == 2 * 5 * 2
    assert {r.task for r in runs} == {"dial-turn", "door-open", "drawer-open", "lever-pull",
                                       "plate-slide"}
    assert runs[0].key == "smoke/multimodal/bc/dial-turn/seed0"


def test_multitask_suite_expands_method_seed():
    runs = plan("paper", ["doordrawer"], ["bc"])
    assert [(r.task, r.seed) for r in runs] == [(None, s) for s in range(6)]
    assert runs[0].target == "baselines.bc:make"


def test_restrictions_and_module_factory_targets():
    runs = plan("cpu", ["multimodal"], ["baselines.random_agent:make"], seeds=[1],
                tasks=["door-open"])
    assert [(r.method, r.task, r.seed) for r in runs] == [("random", "door-open", 1)]


def test_unknown_method_is_an_error():
    with pytest.raises(ValueError, match="unknown method .no-such-method.; known: acl, bc"):
        plan("smoke", ["toy"], ["no-such-method"])


def test_finished_runs_are_skipped(tmp_path):
    runs = plan("smoke", ["toy"], ["random"])
    assert pending(runs, tmp_path) == runs
    run(runs[0], tmp_path, tmp_path / "work", threads=1)
    assert pending(runs, tmp_path) == runs[1:]
    runs[1].result_path(tmp_path).parent.mkdir(parents=True, exist_ok=True)
    runs[1].result_path(tmp_path).write_text("{broken")  # a bad file is rerun, not trusted
    assert pending(runs, tmp_path) == runs[1:]


def test_results_of_another_config_are_rerun(tmp_path):
    import json

    (spec,) = plan("smoke", ["toy"], ["random"], seeds=[0])
    path = run(spec, tmp_path, tmp_path / "work", threads=1)
    assert pending([spec], tmp_path) == []
    raw = json.loads(path.read_text())
    raw["config_hash"] = "f" * 16
    path.write_text(json.dumps(raw))
    assert pending([spec], tmp_path) == [spec]


def test_profile_overrides_are_recorded_and_a_changed_file_reruns(
        tmp_path, monkeypatch, request):
    from benchmark import configs
    from benchmark.results import load_result

    folder = tmp_path / "configs"
    monkeypatch.setattr(configs, "override_file",
                        lambda pkg, suite, profile: folder / f"{suite}-{profile}.toml")
    configs._read.cache_clear()
    request.addfinalizer(configs._read.cache_clear)
    (tmp_path / "configs").mkdir()
    override = tmp_path / "configs" / "toy-smoke.toml"
    override.write_text("[methods.bc]\nhidden = [32]\n")
    (spec,) = plan("smoke", ["toy"], ["bc"], seeds=[0])
    result = load_result(run(spec, tmp_path, tmp_path / "work", threads=1))
    assert result.config["hidden"] == [32]
    assert pending([spec], tmp_path) == []
    configs._read.cache_clear()
    override.write_text("[methods.bc]\nhidden = [16]\n")
    assert pending([spec], tmp_path) == [spec]


def test_plan_is_seed_major():
    runs = plan("cpu", ["doordrawer"], ["uds", "cuds"], seeds=[0, 1])
    assert [(r.seed, r.method) for r in runs] == [(0, "uds"), (0, "cuds"), (1, "uds"),
                                                  (1, "cuds")]


def test_time_left_is_the_median_wall_time_of_each_methods_finished_runs(tmp_path):
    import json

    from benchmark.runner.cli import _time_left
    from benchmark.runner.plan import remaining_seconds

    runs = plan("smoke", ["multimodal"], ["bc", "random"], seeds=[0, 1])
    random = [r for r in runs if r.method == "random"]
    for r, wall in zip(random[:3], (100.0, 400.0, 200.0), strict=True):
        r.result_path(tmp_path).parent.mkdir(parents=True, exist_ok=True)
        r.result_path(tmp_path).write_text(json.dumps({"wall_time_s": wall}))
    bc0 = next(r for r in runs if r.method == "bc" and r.seed == 0)
    bc0.result_path(tmp_path).parent.mkdir(parents=True, exist_ok=True)
    bc0.result_path(tmp_path).write_text(json.dumps({"wall_time_s": 900.0}))
    done = {r.key for r in random[:3]} | {bc0.key}
    todo = [r for r in runs if r.key not in done]
    # random: 7 runs to do at the median 200 s; BC: the 9 remaining per-task runs are two
    # trainings (one a seed, task-agnostic), each at the one finished run's 900 s.
    assert remaining_seconds(runs, todo, tmp_path) == (7 * 200.0 + 2 * 900.0, 0)
    assert _time_left(runs, todo, tmp_path, 2) == (
        ": ~0.9 run-hours by the median wall time of each method's finished runs "
        "(~0.4 h over 2 workers)")
    only_bc = [r for r in todo if r.method == "bc"]
    bc_runs = [r for r in runs if r.method == "bc"]
    assert remaining_seconds(bc_runs, only_bc, tmp_path) == (1800.0, 0)
    assert remaining_seconds(random, random, tmp_path) == (0.0, 10)  # none finished: unknown
    assert _time_left(random, random, tmp_path, 1) == ""
    random[2].result_path(tmp_path).write_text("{broken")  # an estimate is never an error
    assert remaining_seconds(runs, todo, tmp_path) == (7 * 250.0 + 2 * 900.0, 0)


def test_a_deadline_starts_only_runs_whose_methods_median_ends_before_it(tmp_path, capsys):
    import json

    from benchmark.runner import execute
    from benchmark.runner.cli import parse_deadline
    from benchmark.runner.plan import deadline_gate

    results = tmp_path / "results"
    runs = plan("smoke", ["toy"], ["bc", "random"], seeds=[0, 1])
    first = [r for r in runs if r.seed == 0]
    execute(first, results_root=results, work_root=tmp_path / "w", show_progress=False)
    bc = next(r for r in first if r.method == "bc").result_path(results)
    raw = json.loads(bc.read_text())
    raw["wall_time_s"] = 10_000.0  # as if bc ran 2.8 h on this machine (not part of any hash)
    bc.write_text(json.dumps(raw))
    later = [r for r in runs if r.seed == 1]
    now = 1_000.0
    gate = deadline_gate(runs, results, deadline=now + 100, clock=lambda: now)
    held, ran = "bc", "random"
    assert gate(next(r for r in later if r.method == held)) is not None
    assert gate(next(r for r in later if r.method == ran)) is None
    written = execute(later, results_root=results, work_root=tmp_path / "w",
                      show_progress=False, admit=gate)
    assert [p.parts[-2] for p in written] == [ran]
    assert f"smoke/toy/{held}/seed1: not started: it would take" in capsys.readouterr().err
    # a method with no run of its own goes by its suite's others; with none at all it starts
    other = plan("smoke", ["toy"], ["sleepy_method:make"], seeds=[1])
    assert "the other methods of its suite" in deadline_gate(
        runs, results, deadline=now + 100, clock=lambda: now)(other[0])
    assert deadline_gate(later, tmp_path / "empty", deadline=now, clock=lambda: now)(later[0]) \
        is None
    start = __import__("datetime").datetime(2026, 12, 25, 9, 0, tzinfo=__import__("datetime").UTC)
    assert parse_deadline("90", start) - start.timestamp() == 5400
    assert parse_deadline("30m", start) - start.timestamp() == 1800
    assert parse_deadline("11:45", start) - start.timestamp() == 2 * 3600 + 45 * 60
    assert parse_deadline("08:00", start) - start.timestamp() == 23 * 3600  # the next 08:00
    with pytest.raises(ValueError, match="--deadline 'soon'"):
        parse_deadline("soon", start)
