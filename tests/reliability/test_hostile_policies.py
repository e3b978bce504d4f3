"""A policy that outputs garbage scores 0, and no garbage action reaches the simulator."""

import gymnasium as gym
import numpy as np
import pytest

from benchmark.envs.toy.env import GOALS
from benchmark.evaluate import InvalidActionWarning, evaluate


class Recording(gym.Wrapper):
    """Records every action the simulator is asked to execute."""

    def __init__(self, env):
        super().__init__(env)
        self.actions = []

    def step(self, action):
        self.actions.append(np.array(action, copy=True))
        return self.env.step(action)


@pytest.fixture
def env():
    import benchmark.envs  # noqa: F401  (registers the toy id)

    return Recording(gym.make("Rewardless/ToyReach-v1", task="left").unwrapped)


def reacher(obs, task):  # a policy that solves the toy task
    return np.clip(5 * (GOALS[0] - obs[:2]), -1, 1)


@pytest.mark.parametrize("garbage", [
    None, np.nan, np.full(2, np.nan), np.array([np.inf, 0.0]), np.zeros(3), np.zeros((2, 1)),
    "left", [1.0, None], object(),
])
def test_garbage_actions_end_the_episode_as_a_failure(env, garbage):
    seen = []

    def hostile(obs, task):
        seen.append(obs)
        return reacher(obs, task) if len(seen) < 3 else garbage  # solve first, then garbage

    with pytest.warns(InvalidActionWarning, match="episode ends as a failure"):
        (outcome,) = evaluate(hostile, env, "left", [1_000_000_000])
    assert not outcome.success and outcome.length == 2
    assert all(a.shape == (2,) and np.isfinite(a).all() for a in env.actions)


def test_out_of_range_actions_are_clipped_not_executed_as_is(env):
    (outcome,) = evaluate(lambda obs, task: np.array([-1e6, 0.0]), env, "left", [1_000_000_000])
    assert np.abs(np.stack(env.actions)).max() <= 1.0
    assert outcome.length == 20  # a full, valid episode (clipped actions reach x = -0.5 fast)


def test_a_solving_policy_still_scores(env):
    outcomes = evaluate(reacher, env, "left", [1_000_000_000, 1_000_000_001])
    assert all(o.success for o in outcomes)


def test_a_policy_that_raises_fails_the_run(env):
    def broken(obs, task):
        raise RuntimeError("bug in the method")

    with pytest.raises(RuntimeError, match="bug in the method"):
        evaluate(broken, env, "left", [1_000_000_000])



def _blow_up_at(env, step):
    """A policy that idles, then corrupts the simulator's velocities (the injected instability)."""
    count = {"t": 0}

    def policy(obs, task):
        count["t"] += 1
        if count["t"] == step:
            env.unwrapped.data.qvel[:] = 1e30
        return np.zeros(4, np.float32)

    return policy


def test_an_unstable_simulation_never_resets_into_a_success():
    from benchmark import protocol
    from benchmark.evaluate import UnstableSimulationWarning, make_env

    env = make_env(protocol.get("doordrawer", "smoke"), "drawer-close")
    env.reset(seed=3)
    for _ in range(4):
        env.step(np.zeros(4))
    env.unwrapped.data.qvel[:] = 1e30  # MuJoCo auto-resets the scene: the drawer closes again
    _, _, _, truncated, info = env.step(np.zeros(4))
    assert env.unwrapped.successes()[3]  # unguarded, this step would count as drawer-close
    assert info["unstable"] and truncated
    assert not info["success"] and not info["successes"].any()

    with pytest.warns(UnstableSimulationWarning, match="went unstable"):
        (out,) = evaluate(_blow_up_at(env, 5), env, "drawer-close", [3])
    assert not out.success and out.length == 5
