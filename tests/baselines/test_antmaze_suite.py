"""The data-sharing family runs on the AntMaze suites unchanged: smoke runs through the runner."""

import pytest

from benchmark import protocol
from benchmark.agent import load_method, run_config
from benchmark.results import check, load_result
from benchmark.runner import plan
from benchmark.runner.loop import run


@pytest.mark.parametrize("method", ["no-sharing", "uds"])
def test_a_smoke_run_on_the_tiny_medium_data_gives_a_valid_result(method, tmp_path):
    (spec,) = plan("smoke", ["antmaze-medium"], [method], seeds=[0])
    path = run(spec, tmp_path / "results", tmp_path / "work", threads=1)
    result = load_result(path)
    assert check(result, path) == []
    p = protocol.get("antmaze-medium", "smoke")
    assert [c.step for c in result.checkpoints] == list(p.checkpoint_steps)
    final = result.checkpoints[-1]
    assert {e.task for e in final.evals} == set(p.tasks)
    assert all(len(e.episodes) == p.eval_episodes for e in final.evals)
    assert all(ep.length <= 1000 for e in final.evals for ep in e.episodes)
    # The suite's CQL AntMaze settings reached the learner (baselines/configs/antmaze-*-smoke.toml).
    cql = result.config["cql"]
    assert (cql["cql_alpha"], cql["lagrange"], cql["lagrange_threshold"]) == (5.0, True, 5.0)
    assert (cql["reward_shift"], cql["reward_scale"], cql["bc_steps"]) == (0.5, 4.0, 100)
    assert "critic/alpha_prime" in final.train


@pytest.mark.parametrize("suite", ["antmaze-medium", "antmaze-large"])
@pytest.mark.parametrize("profile", ["paper", "cpu"])
def test_the_suites_cql_settings_are_cqls_antmaze_settings(suite, profile):
    config = run_config(load_method("cds"), suite, profile)
    assert (config.cql.cql_alpha, config.cql.lagrange, config.cql.lagrange_threshold) == (
        5.0, True, 5.0)
    assert (config.cql.reward_shift, config.cql.reward_scale, config.cql.bc_steps) == (
        0.5, 4.0, 40_000)
    assert protocol.get(suite, profile).train_steps > config.cql.bc_steps
