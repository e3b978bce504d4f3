"""The data-sharing family runs on the AntMaze suites unchanged: smoke runs through the runner."""

import functools
import json
from pathlib import Path

import numpy as np
import pytest
import torch

from benchmark import protocol
from benchmark.agent import AgentSpec, load_method, run_config
from benchmark.data import get
from benchmark.evaluate import make_env
from benchmark.results import check, load_result
from benchmark.runner import plan
from benchmark.runner.loop import load_data, run
from benchmark.tasks import task_of

DIAGNOSTICS = Path(__file__).resolve().parents[2] / "docs" / "diagnostics" / "data"


@pytest.fixture(scope="module", autouse=True)
def _tiny_data():
    """Both suites' tiny datasets in the cache: a fresh one regenerates them (seconds)."""
    for suite in ("antmaze-medium", "antmaze-large"):
        get(protocol.get(suite, "smoke").dataset_id)


@pytest.mark.slow
@pytest.mark.parametrize(("suite", "method"), [
    ("antmaze-medium", "no-sharing"), ("antmaze-medium", "uds"), ("antmaze-large", "cds")])
def test_a_smoke_run_on_the_tiny_data_gives_a_valid_result(suite, method, tmp_path):
    (spec,) = plan("smoke", [suite], [method], seeds=[0])
    path = run(spec, tmp_path / "results", tmp_path / "work", threads=1)
    result = load_result(path)
    assert check(result, path) == []
    p = protocol.get(suite, "smoke")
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
    assert (config.cql.actor_lr, config.cql.auto_entropy) == (1e-4, True)  # --policy_lr=1e-4
    if profile == "paper":
        assert (config.cql.num_samples, config.cql.hidden_dims) == (10, (256, 256, 256))
    assert protocol.get(suite, profile).train_steps > config.cql.bc_steps


@pytest.mark.parametrize("suite", ["antmaze-medium", "antmaze-large"])
def test_the_cpu_length_is_the_one_the_committed_curves_chose(suite):
    """The cpu protocol scores what `choose_length.py` chose on medium's curves (large takes it)."""
    choice = json.loads((DIAGNOSTICS / "length-choice-antmaze-medium.json").read_text())
    cpu = protocol.get(suite, "cpu")
    assert cpu.train_steps == choice["chosen"]
    assert (cpu.checkpoint_every, cpu.scored_checkpoints) == (choice["every"], choice["scored"])
    assert cpu.seeds == protocol.get("doordrawer", "cpu").seeds == (0, 1, 2)
    first_scored = cpu.train_steps - (cpu.scored_checkpoints - 1) * cpu.checkpoint_every
    assert first_scored > choice["after"]  # no scored checkpoint is of the warm-up


FAMILY = ("no-sharing", "sharing-all", "cds", "uds", "cuds", "reward-predictor", "vice", "rce")


@functools.cache
def _medium(view):
    p = protocol.get("antmaze-medium", "smoke")
    get(p.dataset_id)  # a fresh cache regenerates the tiny dataset (seconds)
    method = next(load_method(n) for n in FAMILY if load_method(n).data.view == view)
    env = make_env(p)
    spaces = env.observation_space, env.action_space
    env.close()
    return load_data(method, p, None)[0], spaces


@pytest.mark.parametrize("name", FAMILY)
def test_every_data_sharing_method_trains_on_the_tiny_data_unchanged(name):
    """The suite's smoke config, a few updates of every method of door/drawer's family."""
    torch.manual_seed(0)
    method = load_method(name)
    data, (obs_space, act_space) = _medium(method.data.view)
    p = protocol.get("antmaze-medium", "smoke")
    spec = AgentSpec(p.suite, p.tasks, None, obs_space, act_space, data, None, 0)
    agent = method(run_config(method, p.suite, p.profile), spec)
    rng = np.random.default_rng(0)
    for _ in range(5):
        batch = agent.sample(rng)
        info = agent.update(batch)
        assert all(np.isfinite(v) for v in info.values()), info
    np.testing.assert_array_equal(task_of(p.domain, batch["observations"][: len(
        batch["target"])]), batch["target"])
    for task in p.tasks:
        assert act_space.contains(agent.act(obs_space.sample(), task))


@pytest.mark.parametrize(("name", "shared_end"), [("sharing-all", True), ("uds", False)])
def test_a_shared_row_that_reaches_the_target_goal_ends_its_episode(name, shared_end):
    """AntMaze ends an episode at reward 1: a shared row rewarded 1 for its target task (the
    oracle's Sharing All) is terminal there; UDS's shared rows, relabeled 0, bootstrap."""
    method = load_method(name)
    data, (obs_space, act_space) = _medium(method.data.view)
    p = protocol.get("antmaze-medium", "smoke")
    agent = method(run_config(method, p.suite, p.profile),
                   AgentSpec(p.suite, p.tasks, None, obs_space, act_space, data, None, 0))
    assert agent.success_terminates
    rng = np.random.default_rng(0)
    ended, rewarded = [], []
    for _ in range(40):
        batch = agent.sample(rng)
        shared = ~batch["own"]
        ended.append(batch["terminated"][shared])
        rewarded.append(batch["rewards"][shared] >= 1.0)
    ended, rewarded = np.concatenate(ended), np.concatenate(rewarded)
    np.testing.assert_array_equal(ended, rewarded.astype(np.float32))
    assert rewarded.any() == shared_end  # the tiny data put other tasks' goals in shared rows


def test_a_row_into_a_fallen_ant_is_absorbing_for_the_learner():
    """AntMaze's failure state (the ant on its back) marks a row ``absorbing``; no other does."""
    method = load_method("no-sharing")
    data, (obs_space, act_space) = _medium(method.data.view)
    p = protocol.get("antmaze-medium", "smoke")
    agent = method(run_config(method, p.suite, p.profile),
                   AgentSpec(p.suite, p.tasks, None, obs_space, act_space, data, None, 0))
    batch = agent.sample(np.random.default_rng(0))
    flipped = batch["next_observations"].copy()
    flipped[::2, 3:7] = [0.0, 1.0, 0.0, 0.0]  # torso quaternion: 180 degrees about x
    np.testing.assert_array_equal(agent.failed(flipped)[::2], True)
    np.testing.assert_array_equal(batch["absorbing"], agent.failed(batch["next_observations"]))
    assert agent.update({**batch, "next_observations": flipped,
                         "absorbing": agent.failed(flipped).astype(np.float32)})
