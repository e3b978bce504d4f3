"""Contracts every registered domain passes: its record, its env, its roller, its suites."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from benchmark import envs, protocol
from benchmark.data import Behaviour, available_ids, get_spec
from benchmark.tasks import condition_on_task, task_of

DOMAINS = [d.name for d in envs.domains()]


def test_the_builtin_domains_are_found_without_a_list():
    assert {"doordrawer", "multimodal", "toy"} <= set(DOMAINS)
    assert {"doordrawer", "multimodal", "toy"} <= set(protocol.suites())


@pytest.fixture(scope="module", params=DOMAINS)
def domain(request):
    return envs.get(request.param)


@pytest.fixture(scope="module")
def env(domain):
    e = gym.make(domain.env_id, task=domain.tasks[0], images=False)
    yield e
    e.close()


def test_env_passes_gymnasium_check_env(domain, env):
    check_env(env.unwrapped, skip_render_check=True)


def test_every_task_resets_and_truncates_at_the_episode_length(domain, env):
    for task in domain.tasks:
        obs, _ = env.reset(seed=3, options={"task": task})
        assert env.observation_space.contains(obs)
        steps, done = 0, False
        while not done and steps <= domain.episode_steps:
            obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
            steps += 1
            assert set(info) >= {"success", "successes"}
            assert info["successes"].shape == (len(domain.tasks),)
            assert bool(info["success"]) == bool(info["successes"][domain.tasks.index(task)])
            done = terminated or truncated
        assert truncated and steps == domain.episode_steps, (task, steps)


def test_task_indicator_matches_the_env(domain, env):
    if domain.task_indicator is None:
        return
    for i, task in enumerate(domain.tasks):
        obs, _ = env.reset(seed=0, options={"task": task})
        assert task_of(domain.name, obs) == i
        np.testing.assert_array_equal(condition_on_task(domain.name, obs, i), obs)


def test_a_reset_state_is_not_a_failure_state(domain, env):
    """`Domain.failed`: one flag per observation; the start of an episode never failed."""
    obs = np.stack([env.reset(seed=s)[0] for s in range(3)])
    np.testing.assert_array_equal(domain.failed(obs), np.zeros(3, bool))
    if domain.failure is None:
        return
    assert domain.failed(obs[:1])[0] is np.False_


def test_same_seed_same_rollout_through_the_roller(domain):
    roller = domain.make_roller(images=False)
    expert = Behaviour("expert", noise=0.3)
    try:
        a = roller.rollout(domain.tasks[-1], expert, 11)
    except FileNotFoundError as err:  # a behaviour policy that is a trained artifact, not made yet
        pytest.skip(f"{domain.name}: {err}")
    roller.rollout(domain.tasks[0], expert, 5)  # state left behind must not matter
    b = roller.rollout(domain.tasks[-1], expert, 11)
    c = roller.rollout(domain.tasks[-1], expert, 12)
    for field in ("observations", "actions", "rewards", "successes", "terminated", "truncated"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field), err_msg=field)
    assert not np.array_equal(a.observations, c.observations)
    assert a.rewards.shape == (a.length, len(domain.tasks))


def test_suites_and_datasets_agree_with_their_domain(domain):
    for suite in domain.suites:
        for profile in suite.profiles:
            p = protocol.get(suite.name, profile)
            assert (p.domain, p.env_id, p.tasks) == (domain.name, domain.env_id, domain.tasks)
            for did in filter(None, (p.dataset_id, p.success_examples_id)):
                assert did in available_ids(), f"{suite.name}/{profile}: no spec for {did}"
                assert get_spec(did).domain == domain.name


def test_a_second_record_cannot_take_a_name_an_id_or_a_suite(domain):
    with pytest.raises(ValueError, match="registered twice"):
        envs.register(envs.Domain(**{**vars(domain), "episode_steps": domain.episode_steps + 1}))
    other = {**vars(domain), "name": "test-other", "suites": ()}
    with pytest.raises(ValueError, match="already a domain's"):
        envs.register(envs.Domain(**other))
    suites = tuple(dataclasses.replace(s, domain="test-other") for s in domain.suites)
    with pytest.raises(ValueError, match="already a suite"):
        envs.register(envs.Domain(**{**other, "env_id": "Test/Other-v0", "suites": suites}))
    assert "test-other" not in {d.name for d in envs.domains()}
    assert envs.register(domain) is envs.get(domain.name)  # the same record again: a no-op


def test_unknown_domain_names_the_known_ones():
    with pytest.raises(KeyError, match="domains: \\["):
        envs.get("antmaze")
    with pytest.raises(ValueError, match="unknown domain"):
        envs.make_roller("antmaze")


def test_roller_refuses_unknown_tasks_policies_and_params(domain):
    roller = domain.make_roller(images=False)
    with pytest.raises(ValueError, match="unknown .* task 'no-such-task'"):
        roller.rollout("no-such-task", Behaviour("expert"), 0)
    with pytest.raises(ValueError, match="unknown .* behaviour 'sac'"):
        roller.rollout(domain.tasks[0], Behaviour("sac"), 0)
    with pytest.raises(ValueError, match=r"unknown params \['typo'\]"):
        roller.rollout(domain.tasks[0], Behaviour("expert", params=(("typo", 1.0),)), 0)
